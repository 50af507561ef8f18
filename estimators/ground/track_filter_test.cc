#include "skyfix/estimators/ground/track_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

namespace skyfix {
namespace {

// The drone on a circle of 1 m radius at 1.5 m, 1 m/s, positions at 30 Hz with 10 mm noise.
Eigen::Vector3d circle(double t) { return {std::cos(t), std::sin(t), 1.5}; }

TEST(TrackFilter, PredictsThroughAOneSecondOcclusionFlagsItAndRecovers) {
  TrackFilter f;
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 0.01);
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * 1e-4;
  double sum2_tracking = 0, sum2_after = 0, worst_occluded = 0;
  int n_tracking = 0, n_after = 0;
  bool flagged = false;
  for (int k = 0; k <= 300; ++k) {  // 10 s
    const double t = k / 30.0;
    const bool hidden = t >= 4.0 && t < 5.0;
    if (!hidden) f.update(t, circle(t) + Eigen::Vector3d(n(rng), n(rng), n(rng)), R);
    const TrackEstimate e = f.estimate(t);
    const double err = (e.position - circle(t)).norm();
    if (hidden && t > 4.1) {
      EXPECT_EQ(e.status, TrackStatus::kOccluded) << t;
      flagged = true;
      worst_occluded = std::max(worst_occluded, err);
      // The prediction's covariance says how far off it may be.
      EXPECT_LT(err, 3 * std::sqrt(e.covariance.trace())) << t;
    } else if (!hidden) {
      EXPECT_EQ(e.status, TrackStatus::kOk) << t;
      if (t > 1 && t < 4) sum2_tracking += err * err, ++n_tracking;
      if (t > 5.5) sum2_after += err * err, ++n_after;
    }
  }
  const double rms_tracking = std::sqrt(sum2_tracking / n_tracking), rms_after = std::sqrt(sum2_after / n_after);
  std::printf("track: RMS error tracking %.1f mm, after the occlusion %.1f mm; worst in the 1 s occlusion %.0f mm\n",
              1e3 * rms_tracking, 1e3 * rms_after, 1e3 * worst_occluded);
  EXPECT_TRUE(flagged);
  // Better than the detections themselves (10 mm per axis: 17.3 mm RMS in 3D), before and after.
  EXPECT_LT(rms_tracking, 0.0173);
  EXPECT_LT(rms_after, 0.0173);
  // Coasting at constant velocity for 1 s along a 1 m circle at 1 rad/s ends 0.49 m off.
  EXPECT_LT(worst_occluded, 0.6);
  EXPECT_EQ(f.tracks_started(), 1);
  EXPECT_EQ(f.rejected(), 0);
}

TEST(TrackFilter, GatesAnOutlierAndStartsANewTrackAfterItIsLost) {
  TrackFilter f;
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * 1e-4;
  for (int k = 0; k < 30; ++k) f.update(k / 30.0, circle(k / 30.0), R);
  EXPECT_FALSE(f.update(1.0, circle(1.0) + Eigen::Vector3d(0, 0, 1), R));  // 1 m off: a wrong pairing
  EXPECT_EQ(f.rejected(), 1);
  EXPECT_EQ(f.estimate(1.0).status, TrackStatus::kOk);
  EXPECT_EQ(f.estimate(4.0).status, TrackStatus::kLost);
  EXPECT_TRUE(f.update(4.0, Eigen::Vector3d(5, 5, 2), R));  // far away, but the track was lost
  EXPECT_EQ(f.tracks_started(), 2);
  EXPECT_NEAR((f.estimate(4.0).position - Eigen::Vector3d(5, 5, 2)).norm(), 0, 1e-9);
}

}  // namespace
}  // namespace skyfix
