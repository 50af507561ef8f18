#include "skyfix/core/geo/frames.h"

#include <gtest/gtest.h>

namespace skyfix::geo {

TEST(Frames, YawPitchRollMapBodyAxesIntoEnu) {
  // Heading east, level: forward (body x) points east.
  EXPECT_TRUE((attitude_from_ypr_deg(90, 0, 0) * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  // Heading north: forward is north, right (body y) is east, down (body z) is ENU -z.
  const Eigen::Quaterniond n = attitude_from_ypr_deg(0, 0, 0);
  EXPECT_TRUE((n * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE((n * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  EXPECT_TRUE((n * Eigen::Vector3d::UnitZ()).isApprox(-Eigen::Vector3d::UnitZ(), 1e-12));
  // A gimbal at pitch -90 looks straight down.
  EXPECT_TRUE((attitude_from_ypr_deg(44, -90, 0) * Eigen::Vector3d::UnitX()).isApprox(-Eigen::Vector3d::UnitZ(), 1e-12));
}

TEST(Frames, EulerRoundTripAndPx4Quaternions) {
  const Eigen::Vector3d ypr = ypr_deg_from_attitude(attitude_from_ypr_deg(231.5, 12.25, -7.5));
  EXPECT_NEAR(ypr.x(), 231.5, 1e-9);
  EXPECT_NEAR(ypr.y(), 12.25, 1e-9);
  EXPECT_NEAR(ypr.z(), -7.5, 1e-9);
  // PX4 identity: FRD aligned with NED, i.e. heading north, level.
  EXPECT_TRUE(attitude_from_px4(1, 0, 0, 0).isApprox(attitude_from_ypr_deg(0, 0, 0), 1e-12));
  // 90 degrees about NED down = heading east.
  const double s = std::sqrt(0.5);
  EXPECT_NEAR(ypr_deg_from_attitude(attitude_from_px4(s, 0, 0, s)).x(), 90, 1e-9);
}

}  // namespace skyfix::geo
