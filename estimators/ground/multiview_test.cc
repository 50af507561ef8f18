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

}  // namespace
}  // namespace skyfix
