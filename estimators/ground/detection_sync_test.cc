#include "skyfix/estimators/ground/detection_sync.h"

#include <gtest/gtest.h>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {
namespace {

// Camera 0 at 30 Hz; camera 1 exposes 13.7 ms later. A pixel track linear in time comes back
// exactly at camera 0's times; a first frame or one after a gap keeps its own pixel, flagged.
TEST(DetectionInterpolator, BringsLaterFramesBackToTheSetTimeAndFlagsTheOnesItCannot) {
  auto track = [](double t) { return Eigen::Vector2d(100 + 300 * t, 50 - 120 * t); };
  DetectionInterpolator d(2);
  const double phase = 0.0137;
  for (int k = 0; k < 10; ++k) {
    const double t0 = k / 30.0, t1 = t0 + phase;
    const SyncedPixels s = d.add(t0, {{t0, track(t0)}, {t1, track(t1)}});
    ASSERT_EQ(s.pixels.size(), 2u);
    EXPECT_NEAR(s.skew_s, phase, 1e-12);
    EXPECT_EQ(s.interpolated, k > 0) << k;
    EXPECT_NEAR((s.pixels[0] - track(t0)).norm(), 0, 1e-9);
    const Eigen::Vector2d expected = k > 0 ? track(t0) : track(t1);
    EXPECT_NEAR((s.pixels[1] - expected).norm(), 0, 1e-9) << k;
  }
  // A 0.5 s gap (an occlusion): the first set after it is not interpolated.
  const double t0 = 1.0, t1 = t0 + phase;
  EXPECT_FALSE(d.add(t0, {{t0, track(t0)}, {t1, track(t1)}}).interpolated);
  EXPECT_THROW(d.add(t0, {{t0, track(t0)}}), Error);
}

TEST(DetectionInterpolator, WithInterpolationOffEachCameraKeepsItsOwnPixel) {
  DetectionInterpolator d(2, {0.1, false});
  d.add(0, {{0, {0, 0}}, {0.01, {1, 1}}});
  const SyncedPixels s = d.add(0.033, {{0.033, {3, 3}}, {0.043, {4, 4}}});
  EXPECT_FALSE(s.interpolated);
  EXPECT_EQ(s.pixels[1], Eigen::Vector2d(4, 4));
}

}  // namespace
}  // namespace skyfix
