// Direct georeferencing math: the blur metric, Helmert fitting, footprints, selection, the
// camera clock offset.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <random>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/estimators/georef/blur.h"
#include "skyfix/estimators/georef/clock_offset.h"
#include "skyfix/estimators/georef/crete_reference_test.h"
#include "skyfix/estimators/georef/footprint.h"
#include "skyfix/estimators/georef/georef_job.h"
#include "skyfix/estimators/georef/helmert.h"
#include "skyfix/estimators/georef/selection.h"
#include "skyfix/estimators/georef/yaw_check.h"
#include "skyfix/test/kit/images.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

cv::Mat texture(int w, int h, int seed) { return testing::multiscale_texture(w, h, seed); }

TEST(Blur, EqualsTheStepsOfThePaperWrittenOutInTheTest) {
  const cv::Mat img = texture(257, 181, 1);
  const BlurScore s = crete_blur_score(img);
  const BlurScore r = testing::crete_blur_reference(img);
  EXPECT_NEAR(s.vertical, r.vertical, 1e-9);
  EXPECT_NEAR(s.horizontal, r.horizontal, 1e-9);
  EXPECT_NEAR(s.blur, r.blur, 1e-9);
  // A colour image is measured on its luminance.
  cv::Mat bgr;
  cv::cvtColor(img, bgr, cv::COLOR_GRAY2BGR);
  EXPECT_NEAR(crete_blur(bgr), s.blur, 1e-12);
}

TEST(Blur, GrowsMonotonicallyWithGaussianBlurAndWithMotionBlur) {
  const cv::Mat img = texture(400, 300, 2);
  double last = crete_blur(img);
  EXPECT_LT(last, 0.35);
  for (double sigma : {0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0}) {
    cv::Mat b;
    cv::GaussianBlur(img, b, {0, 0}, sigma);
    const double v = crete_blur(b);
    EXPECT_GT(v, last) << "sigma " << sigma;
    last = v;
  }
  EXPECT_GT(last, 0.35);
  last = crete_blur(img);
  for (int len : {3, 5, 9, 15, 25}) {  // horizontal motion blur: the horizontal ratio rises
    cv::Mat b;
    cv::blur(img, b, {len, 1});
    const BlurScore v = crete_blur_score(b);
    EXPECT_GT(v.horizontal, last) << "length " << len;
    EXPECT_EQ(v.blur, v.horizontal);
    last = v.horizontal;
  }
}

TEST(Blur, RefusesImagesTooSmallOrWithoutVariation) {
  EXPECT_THROW(crete_blur(cv::Mat(10, 10, CV_8U, cv::Scalar(3))), Error);
  EXPECT_THROW(crete_blur(cv::Mat(50, 50, CV_8U, cv::Scalar(3))), Error);
}

// A 7-parameter transform with known values and noisy targets.
struct HelmertCase {
  std::vector<Eigen::Vector3d> from, to, to_clean;
  Eigen::Vector3d t{412345.6, 5187654.3, 158.2}, angles{0.002, -0.0015, 0.7};
  double s = 1.0004;
  HelmertCase(int n, double sigma, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> xy(-200, 200), z(-10, 30);
    std::normal_distribution<double> noise(0, sigma);
    const Eigen::Matrix3d r = rotation_from_opk(angles);
    for (int i = 0; i < n; ++i) {
      from.emplace_back(xy(rng), xy(rng), z(rng));
      to_clean.push_back(t + s * (r * from.back()));
      to.push_back(to_clean.back() + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
  }
};

TEST(Helmert, RecoversTheTransformWithoutNoiseExactly) {
  HelmertCase c(12, 0, 1);
  const HelmertResult h = fit_helmert(c.from, c.to_clean);
  EXPECT_NEAR((h.translation - c.t).norm(), 0, 1e-5);
  EXPECT_NEAR((h.angles_rad - c.angles).norm(), 0, 1e-11);
  EXPECT_NEAR(h.scale, c.s, 1e-12);
  EXPECT_LT(h.residual_rms_m, 1e-6);
  for (std::size_t i = 0; i < c.from.size(); ++i) EXPECT_NEAR((h.apply(c.from[i]) - c.to_clean[i]).norm(), 0, 1e-6);
}

TEST(Helmert, FormalErrorsAgreeWithTheMonteCarloSpreadWithin20Percent) {
  const int n = 20, trials = 400;
  const double sigma = 0.05;
  std::vector<Eigen::Matrix<double, 7, 1>> est;
  Eigen::Matrix<double, 7, 1> formal = Eigen::Matrix<double, 7, 1>::Zero();
  double rms = 0;
  HelmertCase geometry(n, 0, 5);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0, sigma);
  for (int k = 0; k < trials; ++k) {
    std::vector<Eigen::Vector3d> to = geometry.to_clean;
    for (auto& p : to) p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    const HelmertResult h = fit_helmert(geometry.from, to);
    Eigen::Matrix<double, 7, 1> v;
    v << h.shift_at_centroid, h.angles_rad, h.scale;
    est.push_back(v);
    Eigen::Matrix<double, 7, 1> f;
    f << h.sigma_translation_m, h.sigma_angles_rad, h.sigma_scale;
    formal += f / trials;
    rms += h.residual_rms_m / trials;
  }
  Eigen::Matrix<double, 7, 1> mean = Eigen::Matrix<double, 7, 1>::Zero(), spread = Eigen::Matrix<double, 7, 1>::Zero();
  for (const auto& v : est) mean += v / trials;
  for (const auto& v : est) spread += (v - mean).cwiseAbs2() / (trials - 1);
  spread = spread.cwiseSqrt();
  const char* names[7] = {"tx", "ty", "tz", "omega", "phi", "kappa", "scale"};
  for (int k = 0; k < 7; ++k) {
    std::printf("%-6s formal / Monte Carlo spread = %.3f\n", names[k], formal[k] / spread[k]);
    EXPECT_NEAR(formal[k] / spread[k], 1.0, 0.2) << names[k] << ": formal " << formal[k] << ", spread " << spread[k];
  }
  std::printf("residual RMS %.5f m, sigma sqrt((3n-7)/3n) = %.5f m\n", rms,
              sigma * std::sqrt((3.0 * n - 7) / (3.0 * n)));
  // Residual RMS per coordinate: sigma sqrt((3n - 7) / 3n).
  EXPECT_NEAR(rms, sigma * std::sqrt((3.0 * n - 7) / (3.0 * n)), 0.05 * sigma);
  // The a priori sigma gives the same errors when it is right.
  HelmertCase one(n, sigma, 9);
  HelmertOptions prior;
  prior.prior_sigma_m = sigma;
  const HelmertResult hp = fit_helmert(one.from, one.to, prior);
  EXPECT_NEAR(hp.sigma_translation_m.x() / formal[0], 1.0, 0.3);
}

TEST(Helmert, ARobustLossResistsAnOutlierAndFlagsIt) {
  HelmertCase c(15, 0.02, 3);
  c.to[4] += Eigen::Vector3d(3.0, -2.0, 1.0);
  const HelmertResult plain = fit_helmert(c.from, c.to);
  HelmertOptions o;
  o.loss = "huber";
  const HelmertResult robust = fit_helmert(c.from, c.to, o);
  const Eigen::Vector3d probe(150, 150, 0);
  const Eigen::Vector3d truth = c.t + c.s * (rotation_from_opk(c.angles) * probe);
  EXPECT_LT((robust.apply(probe) - truth).norm(), (plain.apply(probe) - truth).norm() / 3);
  EXPECT_TRUE(robust.outlier[4]);
  // sigma0 is the inliers' (the noise is 2 cm); the plain fit's is inflated by the outlier.
  EXPECT_NEAR(robust.sigma0_m, 0.02, 0.006) << helmert_report(robust, {});
  EXPECT_GT(plain.sigma0_m, 0.3);
  const std::string report = helmert_report(robust, {});
  EXPECT_NE(report.find("outlier"), std::string::npos);
  EXPECT_NE(report.find("sigma0"), std::string::npos);
}

TEST(Helmert, RefusesTooFewOrCollinearPoints) {
  std::vector<Eigen::Vector3d> a = {{0, 0, 0}, {1, 0, 0}}, b = a;
  EXPECT_THROW(fit_helmert(a, b), Error);
  a.emplace_back(2, 0, 0), b.emplace_back(2, 0, 0);
  try {
    fit_helmert(a, b);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos);
  }
  EXPECT_THROW(fit_helmert(a, {{0, 0, 0}}), Error);
}

TEST(Footprint, ANadirFootprintOnFlatGroundHasTheAreaOfTheCameraGeometry) {
  const auto cam = PinholeCamera::make(1600, 900, 889, 889, 799.5, 449.5);
  CameraPose pose;
  pose.p_world = {10, 20, 40};
  pose.q_world_camera = camera_attitude_from_gimbal(45, -90, 0);
  const Footprint f = ground_footprint(*cam, pose, flat_ground(0));
  ASSERT_TRUE(f.valid) << f.problem;
  const double expect = (1600 * 40.0 / 889) * (900 * 40.0 / 889);
  EXPECT_NEAR(f.area_m2 / expect, 1.0, 1e-9);
  EXPECT_NEAR((f.centre - Eigen::Vector3d(10, 20, 0)).norm(), 0, 1e-3);
  // The image top points along the gimbal yaw (north-east): the top edge's midpoint is NE of
  // the centre.
  const Eigen::Vector3d top_mid = f.ring[3];  // 8 points per edge: index 3..4 is mid-top
  EXPECT_GT(top_mid.x() - 10, 0);
  EXPECT_GT(top_mid.y() - 20, 0);
  // Overlap: itself 1; moved by half the image height along the image's up axis, 0.5.
  EXPECT_NEAR(overlap_fraction(f, f), 1.0, 1e-5);
  CameraPose moved = pose;
  const double half_h = 0.5 * 900 * 40.0 / 889;
  moved.p_world += Eigen::Vector3d(std::sin(M_PI / 4), std::cos(M_PI / 4), 0) * half_h;
  EXPECT_NEAR(overlap_fraction(f, ground_footprint(*cam, moved, flat_ground(0))), 0.5, 1e-4);
}

TEST(Footprint, ObliqueRaysAboveTheHorizonAndGroundOutsideADemAreReported) {
  const auto cam = PinholeCamera::make(640, 480, 300, 300, 319.5, 239.5);
  CameraPose pose;
  pose.p_world = {0, 0, 50};
  pose.q_world_camera = camera_attitude_from_gimbal(0, -20, 0);  // 20 degrees below the horizon, 77 degrees field
  Footprint f = ground_footprint(*cam, pose, flat_ground(0));
  EXPECT_FALSE(f.valid);
  EXPECT_NE(f.problem.find("horizon"), std::string::npos) << f.problem;
  pose.q_world_camera = camera_attitude_from_gimbal(0, -90, 0);
  const GroundHeight small_dem = [](double e, double n) -> std::optional<double> {
    if (std::fabs(e) > 10 || std::fabs(n) > 10) return std::nullopt;
    return 0.1 * e;  // a slope
  };
  f = ground_footprint(*cam, pose, small_dem);
  EXPECT_FALSE(f.valid);
  EXPECT_NE(f.problem.find("DEM does not cover"), std::string::npos) << f.problem;
  // On a sloped DEM that covers it, every ring point lies on the slope.
  const GroundHeight slope = [](double e, double) -> std::optional<double> { return 0.1 * e; };
  f = ground_footprint(*cam, pose, slope);
  ASSERT_TRUE(f.valid) << f.problem;
  for (const auto& p : f.ring) EXPECT_NEAR(p.z(), 0.1 * p.x(), 0.011);
}

TEST(Selection, EachDroppedPhotoCarriesItsReason) {
  std::vector<SelectionItem> items(6);
  for (int i = 0; i < 6; ++i) {
    items[i].name = "p" + std::to_string(i);
    items[i].blur = 0.2;
    items[i].height_m = 70;
    items[i].vertical_speed_mps = 0;
  }
  items[1].blur = 0.41;
  items[2].height_m = 30;
  items[3].vertical_speed_mps = 3.1;
  items[5].dropped = "no capture time";
  select_by_blur(items, 0.35);
  select_by_height(items, 0.15, 2.0);
  EXPECT_EQ(items[0].dropped, "");
  EXPECT_EQ(items[1].dropped, "blurred: 0.41 > 0.35");
  EXPECT_NE(items[2].dropped.find("ascent or descent: 30 m above the ground, cruise 70 m"), std::string::npos)
      << items[2].dropped;
  EXPECT_NE(items[3].dropped.find("climbing at 3.1 m/s"), std::string::npos) << items[3].dropped;
  EXPECT_EQ(items[4].dropped, "");
  EXPECT_EQ(items[5].dropped, "no capture time");
}

TEST(Selection, OverlapThinningKeepsTheTargetBetweenKeptNeighbours) {
  // 11 nadir photos 4 m apart along north, each footprint 40 m long: 90% forward overlap.
  const auto cam = PinholeCamera::make(400, 400, 400, 400, 199.5, 199.5);
  std::vector<SelectionItem> items(11);
  std::vector<Footprint> fp;
  for (int i = 0; i < 11; ++i) {
    items[i].name = "p" + std::to_string(i);
    CameraPose pose;
    pose.p_world = {0, 4.0 * i, 40};
    pose.q_world_camera = camera_attitude_from_gimbal(0, -90, 0);
    fp.push_back(ground_footprint(*cam, pose, flat_ground(0)));
  }
  select_by_overlap(items, fp, 0.8);
  std::vector<int> kept;
  for (int i = 0; i < 11; ++i)
    if (items[i].dropped.empty()) kept.push_back(i);
  // 80% overlap = 8 m steps: every other photo.
  EXPECT_EQ(kept, (std::vector<int>{0, 2, 4, 6, 8, 10}));
  for (std::size_t k = 1; k < kept.size(); ++k) EXPECT_GE(overlap_fraction(fp[kept[k - 1]], fp[kept[k]]), 0.8 - 1e-6);
  EXPECT_NE(items[1].dropped.find("p0 and p2 still overlap by 80%"), std::string::npos) << items[1].dropped;
  EXPECT_NE(items[1].dropped.find("; 4 m from p0"), std::string::npos) << items[1].dropped;
}

TEST(ClockOffset, AKnownOffsetIsRecoveredFromPhotoPositionsAgainstTheTrack) {
  // A track at 1 Hz along a curve; photos every 5 s with positions from the track at their
  // true UTC times, and camera times 4 h 0 min 34.4 s behind.
  GnssTrack t;
  t.source = "sim";
  const Timestamp t0 = utc_ns(2013, 6, 4, 17, 38, 0);
  geo::LocalEnu enu({41, -83, 300});
  for (int k = 0; k <= 400; ++k) {
    const double s = k;
    t.samples.push_back({t0 + seconds_to_ns(s), enu.reverse({200 * std::sin(s / 60), 8 * s, 70}), {}, {}});
  }
  const TrackInterpolator at(t, Interpolation::kHermite);
  std::vector<Timestamp> cam;
  std::vector<Eigen::Vector3d> pos;
  const double offset = 4 * 3600 + 34.4;
  for (double s = 10; s < 390; s += 5) {
    const Timestamp utc = t0 + seconds_to_ns(s);
    cam.push_back(utc - seconds_to_ns(offset));
    pos.push_back(at.state(utc)->p_enu);
  }
  const ClockOffset c = estimate_clock_offset(cam, pos, at);
  EXPECT_NEAR(c.offset_s, offset, 0.01);
  EXPECT_LT(c.median_distance_m, 0.1);
  EXPECT_EQ(c.covered, c.photos);
  // No overlap at all within the search window is an error, not a wrong answer.
  EXPECT_THROW(estimate_clock_offset(cam, pos, at, 3600), Error);
}

// A nadir photo of a ground texture (1 px = 0.1 m, origin at the texture's centre) from a
// camera at (x, y, h) whose image top faces `heading_deg`, through `cam`.
cv::Mat nadir_photo(const cv::Mat& ground, const CameraModel& cam, double x, double y, double h, double heading_deg) {
  CameraPose pose;
  pose.p_world = {x, y, h};
  pose.q_world_camera = camera_attitude_from_gimbal(heading_deg, -90, 0);
  cv::Mat mx(cam.height(), cam.width(), CV_32F), my(cam.height(), cam.width(), CV_32F);
  for (int v = 0; v < cam.height(); ++v)
    for (int u = 0; u < cam.width(); ++u) {
      const auto g = ground_point(cam, pose, flat_ground(0), {double(u), double(v)});
      mx.at<float>(v, u) = static_cast<float>(ground.cols / 2.0 + g->x() / 0.1);
      my.at<float>(v, u) = static_cast<float>(ground.rows / 2.0 - g->y() / 0.1);
    }
  cv::Mat out;
  cv::remap(ground, out, mx, my, cv::INTER_LINEAR);
  return out;
}

TEST(GeorefYawCheck, FindsAYawHalfATurnOffAndLeavesARightOneAlone) {
  const cv::Mat ground = texture(1600, 1600, 4);
  const auto cam = PinholeCamera::make(480, 320, 400, 400, 239.5, 159.5);
  const double h = 40, heading = 30;
  // Photo i at the origin, j 12 m further along the heading.
  const double dx = 12 * std::sin(heading * M_PI / 180), dy = 12 * std::cos(heading * M_PI / 180);
  const cv::Mat img_i = nadir_photo(ground, *cam, 0, 0, h, heading),
                img_j = nadir_photo(ground, *cam, dx, dy, h, heading);
  CameraPose stated;
  stated.p_world = {0, 0, h};
  const Eigen::Vector3d target(dx, dy, 0);
  for (const double error : {0.0, 180.0, 25.0, -90.0}) {
    stated.q_world_camera = camera_attitude_from_gimbal(heading + error, -90, 0);
    const auto c = yaw_from_images(img_i, img_j, *cam, stated, target);
    ASSERT_TRUE(c.has_value()) << "error " << error;
    EXPECT_GT(c->inliers, 30);
    // The correction undoes the error (heading +d is the camera turned by d about its axis).
    EXPECT_NEAR(std::remainder(c->correction_deg + error, 360.0), 0, 1.0)
        << "error " << error << ": " << c->correction_deg;
    const CameraPose fixed = rotate_about_optical_axis(stated, c->correction_deg);
    const auto again = yaw_from_images(img_i, img_j, *cam, fixed, target);
    ASSERT_TRUE(again.has_value());
    EXPECT_NEAR(again->correction_deg, 0, 1.0);
  }
  // Photos that do not overlap give no answer rather than a wrong one.
  const cv::Mat far = nadir_photo(ground, *cam, 60, -60, h, heading);
  EXPECT_FALSE(yaw_from_images(img_i, far, *cam, stated, {60, -60, 0}).has_value());
}

TEST(GeorefJob, RefusesAnOutputFolderHoldingOtherFilesBeforeAnyWork) {
  testing::TempDir dir("georef_out");
  std::filesystem::create_directories(dir / "photos");
  cv::imwrite((dir / "photos" / "a.png").string(), texture(64, 64, 1));  // no EXIF at all
  std::filesystem::create_directories(dir / "out");
  dir.write("out/notes.txt", "mine");
  GeorefOptions o;
  o.photos.path = dir / "photos";
  o.output.path = dir / "out";
  auto message = [&] {
    try {
      run_georef(o);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message().find("holds other files"), std::string::npos);
  EXPECT_EQ(testing::read_file(dir / "out/notes.txt"), "mine");
  o.output.path = o.photos.path;
  EXPECT_NE(message().find("is the photo folder"), std::string::npos);
  // A previous run's folder (it has summary.json) is replaced only once every photo is placed:
  // a job that fails on its inputs leaves the previous products as they were.
  std::filesystem::remove(dir / "out/notes.txt");
  dir.write("out/summary.json", "{}");
  dir.write("out/geo.txt", "EPSG:4326\nold.jpg 1 2 3\n");
  o.output.path = dir / "out";
  EXPECT_NE(message().find("has EXIF GPS"), std::string::npos);  // this photo cannot be placed
  EXPECT_EQ(testing::read_file(dir / "out/geo.txt"), "EPSG:4326\nold.jpg 1 2 3\n");
}

}  // namespace
}  // namespace skyfix
