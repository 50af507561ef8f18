// Sync, reconstruction and curve alignment on a simulated flight over four ground cameras with
// different frame rates, unknown start offsets, 1 px label noise and gaps.
#include <gtest/gtest.h>

#include <random>

#include "skyfix/estimators/evaluation/curve_alignment.h"
#include "skyfix/estimators/ground/frame_sync.h"
#include "skyfix/estimators/ground/multiview.h"
#include "skyfix/test/kit/ground_scene.h"

namespace skyfix {
namespace {

using testing::cameras;
using testing::flight;
using testing::render;
using testing::SimCamera;
using testing::true_sync;

TEST(FrameSync, FindsTheOffsetOfEachCameraWithinHalfAFrame) {
  const auto cams = cameras();
  const auto views = render(cams, 240, 1.0, 1);
  const FrameTrack ref = make_frame_track(*views[0].camera, 1, views[0].pixels, views[0].fps);
  for (std::size_t c = 1; c < cams.size(); ++c) {
    const FrameTrack t = make_frame_track(*views[c].camera, 1, views[c].pixels, views[c].fps);
    const SyncEstimate s = estimate_sync(ref, t);
    double alpha, beta;
    true_sync(cams[0], cams[c], &alpha, &beta);
    ASSERT_TRUE(s.ok) << cams[c].id << ": " << s.why;
    EXPECT_NEAR(s.alpha, alpha, 1e-9) << cams[c].id;
    EXPECT_NEAR(s.beta, beta, 0.5) << cams[c].id;  // measured: 0.16-0.24 frames
    EXPECT_GT(s.inliers, 0.6 * s.pairs) << cams[c].id;
  }
}

TEST(FrameSync, RefusesACameraWithoutAFrameRate) {
  const auto cams = cameras();
  const auto views = render(cams, 60, 1.0, 2);
  const FrameTrack ref = make_frame_track(*views[0].camera, 1, views[0].pixels, views[0].fps);
  const FrameTrack t = make_frame_track(*views[2].camera, 1, views[2].pixels, 0);
  const SyncEstimate s = estimate_sync(ref, t);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.why.find("frame rate"), std::string::npos) << s.why;
}

TEST(FrameSync, SaysSoWhenTheCamerasNeverSeeTheSameMotion) {
  const auto cams = cameras();
  auto views = render(cams, 240, 1.0, 3);
  auto other = render(cams, 240, 1.0, 3);
  // Camera b watches a different flight: the first camera's detections, mirrored and scrambled.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0, 1000);
  for (auto& p : other[1].pixels)
    if (std::isfinite(p.x())) p = {u(rng), u(rng)};
  const FrameTrack ref = make_frame_track(*views[0].camera, 1, views[0].pixels, views[0].fps);
  const FrameTrack t = make_frame_track(*other[1].camera, 1, other[1].pixels, other[1].fps);
  const SyncEstimate s = estimate_sync(ref, t);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.why.find("no offset"), std::string::npos) << s.why;
}

TEST(Multiview, ReconstructsTheFlightFromLabelsAloneToTenCentimetresMedian) {
  const auto cams = cameras();
  const auto views = render(cams, 240, 1.0, 5);
  MultiviewOptions o;
  for (const auto& c : cams) o.surveyed_centres.push_back(c.centre);
  const MultiviewResult r = reconstruct_multiview(views, o);
  ASSERT_TRUE(r.metric);
  for (const auto& c : r.cameras) {
    EXPECT_TRUE(c.posed) << c.id << ": " << c.why;
    EXPECT_LT(c.reprojection_rms_px, 2.0) << c.id;
  }
  // Against the truth at each knot's time (the reference camera's clock).
  std::vector<double> err;
  for (std::size_t k = 0; k < r.points.size(); ++k)
    err.push_back((r.points[k] - flight(cams[0].start_s + (r.frames[k] - 1) / cams[0].fps)).norm());
  std::sort(err.begin(), err.end());
  ASSERT_GT(err.size(), 5000u);
  EXPECT_LT(err[err.size() / 2], 0.10);
  EXPECT_LT(err[err.size() * 9 / 10], 0.25);
}

TEST(Multiview, WithoutSurveyedCentresTheShapeIsRightUpToASimilarity) {
  const auto cams = cameras();
  const auto views = render(cams, 240, 1.0, 6);
  const MultiviewResult r = reconstruct_multiview(views, {});
  ASSERT_FALSE(r.metric);
  std::vector<Eigen::Vector3d> truth;
  for (double f : r.frames) truth.push_back(flight(cams[0].start_s + (f - 1) / cams[0].fps));
  Eigen::Matrix3Xd a(3, truth.size()), b(3, truth.size());
  for (std::size_t k = 0; k < truth.size(); ++k) a.col(k) = r.points[k], b.col(k) = truth[k];
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, true);
  std::vector<double> err;
  for (std::size_t k = 0; k < truth.size(); ++k)
    err.push_back(((T * r.points[k].homogeneous()).head<3>() - truth[k]).norm());
  std::sort(err.begin(), err.end());
  EXPECT_LT(err[err.size() / 2], 0.10);
}

TEST(CurveAlignment, PutsAMovedAndScaledCopyBackOnTheCurve) {
  std::vector<Eigen::Vector3d> curve, pts;
  for (double t = 0; t < 240; t += 0.2) curve.push_back(flight(t));  // about 1 m spacing
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 0.05);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(2.1, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (double t = 20; t < 200; t += 0.05)
    pts.push_back(0.37 * (R * (flight(t) + Eigen::Vector3d(n(rng), n(rng), n(rng)))) + Eigen::Vector3d(5, -3, 2));
  const CurveAlignment a = align_to_curve(pts, curve, Eigen::Vector3d::UnitZ());
  ASSERT_TRUE(a.ok);
  EXPECT_NEAR(a.scale, 1 / 0.37, 0.01);
  EXPECT_LT(a.median_m, 0.06);  // the noise across the track, not the 1 m sample spacing
  EXPECT_LT(a.p90_m, 0.12);
}

// Camera d films only the second half of the flight and the reference only the first: the
// pairwise search has nothing to compare, so d is synced against the trajectory the others
// made, and posed.
TEST(Multiview, SyncsACameraThatNeverSeesTheDroneWithTheReferenceAgainstTheTrajectory) {
  const auto cams = cameras();
  auto views = render(cams, 240, 1.0, 8);
  auto blank = [&](MultiviewView& v, const SimCamera& c, double from_s, double to_s) {
    for (std::size_t k = 0; k < v.pixels.size(); ++k) {
      const double t = c.start_s + static_cast<double>(k) / c.fps;
      if (t >= from_s && t < to_s) v.pixels[k] = Eigen::Vector2d::Constant(NAN);
    }
  };
  blank(views[0], cams[0], 140, 1e9);  // the reference: the first 140 s
  blank(views[3], cams[3], -1e9, 150);  // camera d: after 150 s
  MultiviewOptions o;
  o.reference = 0;
  o.progress = [](const std::string& m) { std::printf("  %s\n", m.c_str()); };
  const MultiviewResult r = reconstruct_multiview(views, o);
  const auto& d = r.cameras[3];
  ASSERT_TRUE(d.posed) << d.why;
  EXPECT_EQ(d.sync_method, "trajectory");
  double alpha, beta;
  true_sync(cams[0], cams[3], &alpha, &beta);
  EXPECT_NEAR(d.sync.alpha, alpha, 1e-4);
  // At the middle of its detections (about 195 s, frame 5470 of d): within a frame.
  const double i = (195 - cams[0].start_s) * cams[0].fps + 1;
  EXPECT_NEAR(d.sync.alpha * i + d.sync.beta, alpha * i + beta, 1.0);
  EXPECT_LT(d.reprojection_rms_px, 2.0);
}

TEST(CurveAlignment, InTimeFindsTheClockOffsetAndSeesAnErrorAlongTheTrack) {
  std::vector<Eigen::Vector3d> curve, pts;
  std::vector<double> curve_t, pts_t;
  for (double t = 0; t < 240; t += 0.1) curve.push_back(flight(t)), curve_t.push_back(t);
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0, 0.03);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-0.8, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  // The points' clock runs 3.7 s behind the track's; from 100 s to 120 s they lag 0.5 s along
  // the path (a time map gone wrong), which the distance across the track does not see.
  for (double t = 10; t < 200; t += 0.05) {
    const double truth = t + 3.7, at = truth >= 100 && truth < 120 ? truth - 0.5 : truth;
    pts.push_back(2.0 * (R * (flight(at) + Eigen::Vector3d(n(rng), n(rng), n(rng)))) + Eigen::Vector3d(1, 2, 3));
    pts_t.push_back(t);
  }
  const CurveAlignment a = align_to_curve(pts, curve, Eigen::Vector3d::UnitZ());
  ASSERT_TRUE(a.ok) << a.why;
  const TimedAlignment m = align_in_time(pts, pts_t, curve, curve_t, a);
  ASSERT_TRUE(m.ok) << m.why;
  EXPECT_NEAR(m.offset_s, 3.7, 0.02);
  EXPECT_NEAR(m.rate, 1.0, 1e-4);
  EXPECT_NEAR(m.scale, 0.5, 0.005);
  EXPECT_LT(m.median_m, 0.1);
  double along = 0, across = 0;
  int k_n = 0;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const double truth = pts_t[k] + 3.7;
    if (truth < 102 || truth >= 118) continue;
    along += m.errors_m[k];
    across += distance_to_polyline(m.apply(pts[k]), curve);
    ++k_n;
  }
  ASSERT_GT(k_n, 100);
  // flight() moves at 3-6 m/s: half a second along the path is metres at the same time.
  EXPECT_GT(along / k_n, 1.0);
  EXPECT_LT(across / k_n, 0.15);
}

TEST(CurveAlignment, RefusesAnImplausibleScaleAndATrajectoryOnOnePoint) {
  std::vector<Eigen::Vector3d> curve, small, spot;
  for (double t = 0; t < 240; t += 0.2) curve.push_back(flight(t));
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0, 1e-4);
  for (double t = 20; t < 200; t += 0.1) {
    small.push_back(0.3 * flight(t));
    spot.push_back(flight(50) + Eigen::Vector3d(n(rng), n(rng), n(rng)));
  }
  CurveAlignmentOptions metric;
  metric.min_scale = 0.5, metric.max_scale = 2;
  const CurveAlignment a = align_to_curve(small, curve, Eigen::Vector3d::UnitZ(), metric);
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.why.find("scale 3.3"), std::string::npos) << a.why;
  EXPECT_TRUE(align_to_curve(small, curve, Eigen::Vector3d::UnitZ()).ok);  // not metric: any scale
  // The ICP's scale is held near the spreads' ratio, so it cannot shrink onto one spot itself;
  // the check still refuses points that end there, and a spread far from the track's.
  EXPECT_NE(degenerate_alignment(spot, curve, 1.0, {}).find("single point"), std::string::npos);
  std::vector<Eigen::Vector3d> large;
  for (const auto& p : small) large.push_back(100 * p);
  EXPECT_NE(degenerate_alignment(large, curve, 1.0, {}).find("outside 0.10 to 10.0 times"), std::string::npos)
      << degenerate_alignment(large, curve, 1.0, {});
  EXPECT_EQ(degenerate_alignment(small, curve, 1.0, {}), "");
}

}  // namespace
}  // namespace skyfix
