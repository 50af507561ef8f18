// KLT tracking and homography odometry: exact geometry, outliers, tilted frames, rendered
// frames from the simulator's world, and dead reckoning's covariance.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <random>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/estimators/odometry/homography_odometry.h"
#include "skyfix/estimators/odometry/klt_tracker.h"
#include "skyfix/estimators/odometry/naive_odometry.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/sim/renderer.h"
#include "skyfix/sensors/sim/world.h"

namespace skyfix {
namespace {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

std::shared_ptr<const CameraModel> camera() { return PinholeCamera::make(640, 480, 500, 500, 319.5, 239.5, {}); }

// q_world_body for an FRD body with compass heading `heading_deg`, roll and pitch.
Quaterniond attitude(double heading_deg, double roll_deg = 0, double pitch_deg = 0) {
  const double d = M_PI / 180;
  // ENU <- NED, then NED <- FRD by yaw (heading), pitch, roll.
  Eigen::Matrix3d enu_ned;
  enu_ned << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  const Quaterniond ned_frd = AngleAxisd(heading_deg * d, Vector3d::UnitZ()) *
                              AngleAxisd(pitch_deg * d, Vector3d::UnitY()) * AngleAxisd(roll_deg * d, Vector3d::UnitX());
  return Quaterniond(enu_ned) * ned_frd;
}

struct Pair {
  std::vector<cv::Point2f> a, b;
};

// Ground points (z = 0) seen from two camera poses.
Pair project_ground(const CameraModel& cam, const FrameGeometry& g0, const Vector3d& c0, const FrameGeometry& g1,
                    const Vector3d& c1, int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-40, 40);
  Pair p;
  while (static_cast<int>(p.a.size()) < n) {
    const Vector3d G(c0.x() + u(rng), c0.y() + u(rng), 0);
    const auto pa = cam.project(g0.q_world_camera.conjugate() * (G - c0));
    const auto pb = cam.project(g1.q_world_camera.conjugate() * (G - c1));
    if (!pa || !pb) continue;
    p.a.emplace_back(static_cast<float>(pa->x()), static_cast<float>(pa->y()));
    p.b.emplace_back(static_cast<float>(pb->x()), static_cast<float>(pb->y()));
  }
  return p;
}

TEST(HomographyOdometry, ExactGeometryGivesTheDisplacementForTiltedFrames) {
  const auto cam = camera();
  std::mt19937 rng(1);
  const Vector3d c0(0, 0, 100), c1(7.0, -3.0, 101.5);
  FrameGeometry g0{attitude(30, 4, -3) * downward_camera_mount(), 100};
  FrameGeometry g1{attitude(33, -2, 5) * downward_camera_mount(), 101.5};
  const Pair p = project_ground(*cam, g0, c0, g1, c1, 200, rng);
  const msg::Displacement d = homography_displacement(p.a, p.b, *cam, g0, g1, HomographyOdometryOptions{});
  ASSERT_TRUE(d.valid) << d.reason;
  EXPECT_NEAR(d.delta_enu.x(), 7.0, 0.01);
  EXPECT_NEAR(d.delta_enu.y(), -3.0, 0.01);
  EXPECT_NEAR(d.delta_enu.z(), 1.5, 1e-9);
  EXPECT_NEAR(d.scale_ratio, 100 / 101.5, 1e-3);
  EXPECT_NEAR(d.heading_deg, 33, 1e-6);
  EXPECT_EQ(d.inliers, 200);
  EXPECT_GT(d.covariance(0, 0), 0);
}

// A yaw that flips while the camera does not turn (brighton-beach's middle line): the level
// points are left rotated by the flip; YawCheck corrects the yaw from that pair on, and the
// displacement comes out right. The flip back returns the offset to zero.
TEST(YawCheck, AFlippedYawIsCorrectedFromTheImagesAndTheFlipBackUndoesIt) {
  const auto cam = camera();
  std::mt19937 rng(2);
  const Vector3d c0(0, 0, 60), c1(-4.0, -5.0, 60), c2(-8.0, -10.0, 60);
  // The camera faces 40 deg throughout; the attitude says 40, then 220 (flipped), then 40.
  const FrameGeometry truth{attitude(40, 1, -2) * downward_camera_mount(), 60};
  const Quaterniond flipped = attitude(220, 1, -2) * downward_camera_mount();
  const Pair p01 = project_ground(*cam, truth, c0, truth, c1, 150, rng);
  const Pair p12 = project_ground(*cam, truth, c1, truth, c2, 150, rng);
  HomographyOdometryOptions o;
  YawCheck check(o);
  LevelMatches m = level_matches(p01.a, p01.b, *cam, truth.q_world_camera, check.corrected(flipped), o);
  EXPECT_NEAR(std::abs(m.rotation_deg), 180, 0.5);
  ASSERT_TRUE(check.contradicts(m));
  EXPECT_NEAR(std::abs(check.offset_deg()), 180, 0.5);
  const Quaterniond q1 = check.corrected(flipped);
  m = level_matches(p01.a, p01.b, *cam, truth.q_world_camera, q1, o);
  EXPECT_NEAR(m.rotation_deg, 0, 0.5);
  EXPECT_FALSE(check.contradicts(m));
  const msg::Displacement d = metric_displacement(m, 60, 60, 0.3, o);
  ASSERT_TRUE(d.valid) << d.reason;
  EXPECT_NEAR(d.delta_enu.x(), -4.0, 0.1);
  EXPECT_NEAR(d.delta_enu.y(), -5.0, 0.1);
  // Back to the true yaw: the images did not turn, the attitude did; the offset returns.
  m = level_matches(p12.a, p12.b, *cam, q1, check.corrected(truth.q_world_camera), o);
  ASSERT_TRUE(check.contradicts(m));
  EXPECT_NEAR(check.offset_deg(), 0, 1.0);
  EXPECT_EQ(check.contradictions(), 2);
}

// Disagreements under the threshold are left to the attitude, and without yaw_correct a
// contradiction changes nothing but the count (the caller refuses the pair).
TEST(YawCheck, SmallDisagreementsAreKeptAndCorrectionCanBeOff) {
  const auto cam = camera();
  std::mt19937 rng(3);
  const FrameGeometry g{attitude(10) * downward_camera_mount(), 80};
  const Pair p = project_ground(*cam, g, Vector3d(0, 0, 80), g, Vector3d(3, 1, 80), 100, rng);
  HomographyOdometryOptions o;
  YawCheck check(o);
  const LevelMatches small = level_matches(p.a, p.b, *cam, g.q_world_camera, attitude(30) * downward_camera_mount(), o);
  EXPECT_NEAR(std::abs(small.rotation_deg), 20, 0.5);
  EXPECT_FALSE(check.contradicts(small));
  o.yaw_correct = false;
  YawCheck flag_only(o);
  const LevelMatches big = level_matches(p.a, p.b, *cam, g.q_world_camera, attitude(100) * downward_camera_mount(), o);
  EXPECT_TRUE(flag_only.contradicts(big));
  EXPECT_EQ(flag_only.offset_deg(), 0);
  EXPECT_EQ(flag_only.contradictions(), 1);
}

TEST(HomographyOdometry, RansacRejectsThirtyPercentOutliers) {
  const auto cam = camera();
  std::mt19937 rng(2);
  const Vector3d c0(0, 0, 80), c1(-4, 9, 80);
  FrameGeometry g0{attitude(200) * downward_camera_mount(), 80}, g1{attitude(200) * downward_camera_mount(), 80};
  Pair p = project_ground(*cam, g0, c0, g1, c1, 300, rng);
  std::uniform_real_distribution<float> px(0, 480);
  for (int i = 0; i < 90; ++i) p.b[i] = {px(rng), px(rng)};
  const msg::Displacement d = homography_displacement(p.a, p.b, *cam, g0, g1, HomographyOdometryOptions{});
  ASSERT_TRUE(d.valid) << d.reason;
  EXPECT_NEAR(d.delta_enu.x(), -4, 0.02);
  EXPECT_NEAR(d.delta_enu.y(), 9, 0.02);
  EXPECT_GE(d.inliers, 205);
  EXPECT_LE(d.inliers, 215);
}

TEST(HomographyOdometry, RefusesTooFewPointsAndLowHeight) {
  const auto cam = camera();
  std::mt19937 rng(3);
  FrameGeometry g{attitude(0) * downward_camera_mount(), 50};
  const Pair p = project_ground(*cam, g, {0, 0, 50}, g, {1, 0, 50}, 10, rng);
  EXPECT_FALSE(homography_displacement(p.a, p.b, *cam, g, g, HomographyOdometryOptions{}).valid);
  FrameGeometry low{attitude(0) * downward_camera_mount(), 1};
  const Pair many = project_ground(*cam, g, {0, 0, 50}, g, {1, 0, 50}, 50, rng);
  const auto d = homography_displacement(many.a, many.b, *cam, low, low, HomographyOdometryOptions{});
  EXPECT_FALSE(d.valid);
  EXPECT_NE(d.reason.find("min_height_m"), std::string::npos);
}

TEST(HeightFilter, ImageScaleRatiosCutBarometerNoise) {
  HeightFilter f(2.0, 0.3);
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0, 0.3);
  double h = 100, se = 0;
  int n = 0;
  for (int k = 0; k < 2000; ++k) {
    const double prev = h;
    h = 100 + 10 * std::sin(k * 0.005);  // climbing and descending 10 m
    const double est = f.update(h + noise(rng), prev / h, 0.1);
    if (k > 100) se += (est - h) * (est - h), ++n;
  }
  const double rms = std::sqrt(se / n);
  EXPECT_LT(rms, 0.3 / 3);  // at least 3x less noise than the barometer
  EXPECT_NEAR(f.sigma_m(), 0.3 * std::sqrt((1 - std::exp(-0.05)) / (1 + std::exp(-0.05))), 1e-12);
}

TEST(DeadReckoning, SumsDisplacementsAndGrowsTheCovarianceAcrossTrack) {
  DeadReckoning dr(1.0);
  dr.anchor({10, 20, 100}, Eigen::Matrix3d::Identity());
  msg::Displacement d;
  d.valid = true;
  d.dt_s = 1;
  d.delta_enu = {10, 0, 0};
  d.covariance = Eigen::Matrix3d::Identity() * 0.01;
  for (int i = 0; i < 100; ++i) dr.add(d);
  EXPECT_NEAR(dr.position().x(), 1010, 1e-9);
  EXPECT_NEAR(dr.distance_m(), 1000, 1e-9);
  const Eigen::Matrix3d P = dr.covariance();
  const double across = std::pow(1000 * M_PI / 180, 2);  // 1 deg of heading over 1 km
  EXPECT_NEAR(P(1, 1), 1 + 1 + across, 1e-6);
  EXPECT_NEAR(P(0, 0), 2, 1e-9);
  msg::Displacement lost;
  lost.dt_s = 0.5;
  dr.add(lost);  // coasts at 10 m/s
  EXPECT_NEAR(dr.position().x(), 1015, 1e-9);
  EXPECT_EQ(dr.coasted(), 1);
  // Along the heading (a fixed wing): north at the same speed (no northward course flown yet),
  // then a 90 deg turn shortens it.
  dr.add(lost, 2.0, CoastHeadings{0, 0});
  EXPECT_NEAR(dr.position().x(), 1015, 1e-9);
  EXPECT_NEAR(dr.position().y(), 25, 1e-9);
  dr.add(lost, 2.0, CoastHeadings{0, 90});
  EXPECT_NEAR(dr.position().x(), 1015 + 2.5, 1e-9);
  EXPECT_NEAR(dr.position().y(), 25 + 2.5, 1e-9);
  EXPECT_NEAR(coast_direction(45, 225).norm(), 0, 1e-12);  // a U-turn: no direction
}

// A fixed wing in wind: 6 m/s upwind (east), 12 m/s downwind (west). A failed pair on the
// east leg coasts at the east leg's speed, not at the last (west) one, and a U-turn from the
// west leg onto the east one drifts west by the difference, as the wind carries the turn.
TEST(DeadReckoning, AFixedWingCoastsAtTheSpeedFlownOnEachCourse) {
  DeadReckoning dr;
  dr.anchor(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity());
  msg::Displacement d;
  d.valid = true;
  d.dt_s = 1;
  d.covariance = Eigen::Matrix3d::Identity() * 0.01;
  for (double course : {85.0, 90.0, 95.0}) {
    const double yaw = geo::heading_deg_to_enu_yaw_rad(course);
    d.delta_enu = {6 * std::cos(yaw), 6 * std::sin(yaw), 0};
    dr.add(d);
  }
  d.delta_enu = {-12, 0, 0};
  dr.add(d);
  dr.add(d);
  const Eigen::Vector3d p0 = dr.position();
  msg::Displacement lost;
  lost.dt_s = 2;
  dr.add(lost, 2.0, CoastHeadings{90, 90});
  EXPECT_NEAR(dr.position().x() - p0.x(), 12, 1e-6);  // 6 m/s, not the last 12 m/s
  EXPECT_NEAR(dr.position().y() - p0.y(), 0, 1e-6);
  dr.add(lost, 2.0, CoastHeadings{270, 90});
  EXPECT_NEAR(dr.position().x() - p0.x(), 12 - 6, 1e-6);  // (12 west + 6 east) / 2 x 2 s
  // A course never flown (north) takes the last speed.
  dr.add(lost, 2.0, CoastHeadings{0, 0});
  EXPECT_NEAR(dr.position().y() - p0.y(), 24, 1e-6);
  CourseSpeeds c(20);
  EXPECT_TRUE(std::isnan(c.speed(0)));
  c.add(350, 5);
  c.add(10, 7);
  EXPECT_NEAR(c.speed(0), 6, 1e-9);  // across north
  EXPECT_TRUE(std::isnan(c.speed(90)));
}

// The naive script's step: a pure image shift of the principal point, x height / f, turned
// by the heading (image up); roll and pitch are not its business.
TEST(NaiveOdometry, ImageShiftTimesHeightOverFocalTurnedByTheHeading) {
  const auto cam = camera();
  std::vector<cv::Point2f> a, b;
  for (int i = 0; i < 50; ++i) {
    const cv::Point2f p(40.f + 11 * (i % 10), 60.f + 37 * (i / 10));
    a.push_back(p);
    b.push_back(p + cv::Point2f(0, 25));  // the ground moved down the image: the camera went forward
  }
  const msg::Displacement d = naive_displacement(a, b, *cam, 90, 100, 3, 15);
  ASSERT_TRUE(d.valid) << d.reason;
  EXPECT_NEAR(d.delta_enu.x(), 25 * 100 / 500.0, 1e-6);  // heading east: forward is east
  EXPECT_NEAR(d.delta_enu.y(), 0, 1e-6);
  EXPECT_FALSE(naive_displacement({a.begin(), a.begin() + 5}, {b.begin(), b.begin() + 5}, *cam, 0, 100, 3, 15).valid);
}

cv::Mat textured(int w, int h, int seed) {
  cv::Mat noise(h, w, CV_8U);
  cv::RNG r(seed);
  r.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::Mat img;
  cv::GaussianBlur(noise, img, cv::Size(0, 0), 2.0);
  cv::normalize(img, img, 0, 255, cv::NORM_MINMAX);
  return img;
}

TEST(KltTracker, TracksAKnownShiftAndSpreadsTracksOverTheImage) {
  const cv::Mat big = textured(800, 600, 5);
  const cv::Mat a = big(cv::Rect(50, 50, 640, 480)).clone();
  const cv::Mat b = big(cv::Rect(57, 46, 640, 480)).clone();  // content moves by (-7, +4)
  KltTracker klt(KltOptions{});
  const KltResult r0 = klt.track(a);
  EXPECT_TRUE(r0.first);
  EXPECT_GE(r0.detected, 200);
  // Every cell of the 4x4 grid holds tracks.
  std::vector<int> cells(16, 0);
  const KltResult r1 = klt.track(b);
  ASSERT_GE(r1.current.size(), 200u);
  // Tracks whose window stays inside both frames are sub-pixel; at the border it is cut.
  std::vector<double> err;
  for (std::size_t i = 0; i < r1.current.size(); ++i) {
    const cv::Point2f c = r1.current[i];
    if (c.x > 15 && c.y > 15 && c.x < 625 && c.y < 465) err.push_back(cv::norm(c - r1.previous[i] - cv::Point2f(-7, 4)));
    ++cells[std::min(3, int(r1.previous[i].y / 120)) * 4 + std::min(3, int(r1.previous[i].x / 160))];
  }
  std::sort(err.begin(), err.end());
  ASSERT_GE(err.size(), 150u);
  EXPECT_LT(err[err.size() / 2], 0.05);
  EXPECT_LT(err[err.size() * 95 / 100], 0.2);
  for (int c : cells) EXPECT_GT(c, 3);
}

TEST(KltTracker, ForwardBackwardCheckDropsTracksOnAChangedImage) {
  KltTracker klt(KltOptions{});
  klt.track(textured(640, 480, 7));
  const KltResult r = klt.track(textured(640, 480, 8));  // unrelated content: nothing tracks
  EXPECT_LT(r.current.size(), r.tracked / 5 + 1u);
  EXPECT_GT(r.lost_fb + r.lost_flow, r.tracked * 4 / 5);
  EXPECT_GT(r.detected, 0);  // refilled
}

// A fisheye whose ground-plane odometry keeps rays within 45 deg of the axis: the cone is a
// disc of radius f * theta_d(45 deg) about the principal point, and with it as the mask the
// tracker spends its whole budget there (without: about a fifth of it, the inner 4 cells of 16).
TEST(KltTracker, AMaskKeepsTheTrackBudgetInsideAFisheyeCone) {
  const auto fe = FisheyeCamera::make(800, 800, 260, 260, 399.5, 399.5, {0.05, -0.01, 0.002, -0.0005});
  const cv::Mat cone = ray_cone_mask(*fe, 45);
  const double t = M_PI / 4, r = 260 * (t + 0.05 * std::pow(t, 3) - 0.01 * std::pow(t, 5) + 0.002 * std::pow(t, 7) -
                                        0.0005 * std::pow(t, 9));
  EXPECT_NEAR(cv::countNonZero(cone), M_PI * r * r, 2 * M_PI * r);  // the disc, to a pixel of its rim
  EXPECT_EQ(cone.at<unsigned char>(400, 400 + static_cast<int>(r) - 2), 255);
  EXPECT_EQ(cone.at<unsigned char>(400, 400 + static_cast<int>(r) + 2), 0);

  const cv::Mat big = textured(900, 900, 11);
  const cv::Mat a = big(cv::Rect(50, 50, 800, 800)).clone(), b = big(cv::Rect(56, 47, 800, 800)).clone();
  const auto inside = [&](const std::vector<cv::Point2f>& pts) {
    int n = 0;
    for (const auto& p : pts) n += cone.at<unsigned char>(static_cast<int>(p.y + 0.5f), static_cast<int>(p.x + 0.5f)) > 0;
    return n;
  };
  KltTracker plain(KltOptions{}), masked(KltOptions{});
  masked.set_mask(cone);
  plain.track(a);
  masked.track(a);
  const KltResult rp = plain.track(b), rm = masked.track(b);
  EXPECT_LT(inside(rp.current), 100);  // the default's 300 spread over the whole frame
  EXPECT_GE(static_cast<int>(rm.current.size()), 250);
  EXPECT_EQ(inside(rm.current), static_cast<int>(rm.current.size()));  // every track in the cone
  EXPECT_EQ(inside(rm.previous), static_cast<int>(rm.previous.size()));
  EXPECT_THROW(masked.track(textured(640, 480, 3)), Error);  // not the mask's size
  EXPECT_THROW(masked.set_mask(cv::Mat(800, 800, CV_8U, cv::Scalar(0))), Error);  // keeps nothing
}

TEST(HomographyOdometry, RenderedFramesGiveTheDisplacementWithinOnePercent) {
  sim::WorldOptions wo;
  wo.size_px = 1024;
  wo.fields = 12, wo.roads = 2, wo.villages = 2, wo.lakes = 1, wo.trees = 600;
  const auto world = std::make_shared<const GeoRaster>(sim::generate_world(wo));
  const auto cam = camera();
  sim::Renderer renderer(world, cam);
  KltTracker klt(KltOptions{});  // a 50 px step: five frames' motion at 10 Hz and 10 m/s
  const Quaterniond q0 = attitude(30, 2, -1), q1 = attitude(31, -1, 2);
  const Vector3d c0(0, 0, 100), c1(0.5 * 10, std::sqrt(3) / 2 * 10, 100.4);
  const FrameGeometry g0{q0 * downward_camera_mount(), 100}, g1{q1 * downward_camera_mount(), 100.4};
  cv::Mat f0 = renderer.render({g0.q_world_camera, c0}), f1 = renderer.render({g1.q_world_camera, c1});
  if (f0.channels() == 3) cv::cvtColor(f0, f0, cv::COLOR_BGR2GRAY);
  if (f1.channels() == 3) cv::cvtColor(f1, f1, cv::COLOR_BGR2GRAY);
  klt.track(f0);
  const KltResult r = klt.track(f1);
  const msg::Displacement d = homography_displacement(r.previous, r.current, *cam, g0, g1, HomographyOdometryOptions{});
  ASSERT_TRUE(d.valid) << d.reason;
  const Eigen::Vector2d err = d.delta_enu.head<2>() - (c1 - c0).head<2>();
  EXPECT_LT(err.norm(), 0.1) << d.delta_enu.transpose();  // 1% of the 10 m step
  EXPECT_GT(d.inliers, 100) << r.tracked << " tracked, " << r.current.size() << " survived, flow " << r.lost_flow << " fb " << r.lost_fb;
}

}  // namespace
}  // namespace skyfix
