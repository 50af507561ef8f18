// The running homography odometry: summed from a GNSS anchor, coasting through a failed pair,
// refusing poor fixes, anchoring once without reanchor, and the naive reference's reuse of the
// last step.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <random>

#include "skyfix/core/geo/geodesy.h"
#include "skyfix/estimators/odometry/anchored_odometry.h"

namespace skyfix {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

std::shared_ptr<const CameraModel> camera() { return PinholeCamera::make(640, 480, 500, 500, 319.5, 239.5, {}); }

// A level camera looking down, heading north: q_world_camera (ENU <- NED <- FRD body, then the mount).
Quaterniond level() {
  Eigen::Matrix3d enu_ned;
  enu_ned << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  return Quaterniond(enu_ned) * downward_camera_mount();
}

// The same ground points (z = 0) seen from c0 and c1 by a level camera.
void tracks(const CameraModel& cam, const Vector3d& c0, const Vector3d& c1, std::vector<cv::Point2f>& a,
            std::vector<cv::Point2f>& b) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-40, 40);
  a.clear();
  b.clear();
  for (int tries = 0; a.size() < 150 && tries < 10000; ++tries) {
    const Vector3d G(c0.x() + u(rng), c0.y() + u(rng), 0);
    const auto pa = cam.project(level().conjugate() * (G - c0));
    const auto pb = cam.project(level().conjugate() * (G - c1));
    if (!pa || !pb) continue;
    a.emplace_back(float(pa->x()), float(pa->y()));
    b.emplace_back(float(pb->x()), float(pb->y()));
  }
}

msg::GnssFix fix_at(const geo::UtmCoord& u, double h_std) {
  const geo::LatLon ll = geo::from_utm(u);
  msg::GnssFix f;
  f.lat_deg = ll.lat_deg;
  f.lon_deg = ll.lon_deg;
  f.alt_m = 100;
  f.h_std_m = h_std;
  f.v_std_m = 2;
  return f;
}

constexpr Timestamp kStep = 100'000'000;  // 10 Hz

TEST(AnchoredOdometry, SumsTheFlightFromTheFixAndCoastsThroughAFailedPair) {
  const auto cam = camera();
  AnchoredOdometryOptions o;
  o.height_smoothing_s = 0;
  AnchoredOdometry odo(o, "test");
  const geo::UtmCoord start{500000, 4000000, 33, true};
  EXPECT_TRUE(odo.add_fix(0, fix_at(start, 1.0)));
  std::vector<cv::Point2f> a, b;
  AnchoredOdometry::Step s = odo.frame(0, a, b, *cam, level(), 100);
  EXPECT_FALSE(s.delta);
  ASSERT_EQ(s.pose.utm_zone, 33);
  EXPECT_NEAR(s.pose.east_m, 500000, 1e-3);
  // North at 10 m/s for 10 frames.
  for (int k = 1; k <= 10; ++k) {
    tracks(*cam, {0, (k - 1) * 1.0, 100}, {0, k * 1.0, 100}, a, b);
    s = odo.frame(k * kStep, a, b, *cam, level(), 100);
    ASSERT_TRUE(s.delta && s.delta->valid) << (s.delta ? s.delta->reason : "no delta");
  }
  EXPECT_NEAR(s.pose.north_m - 4000000, 10.0, 0.05);
  EXPECT_NEAR(s.pose.east_m - 500000, 0.0, 0.05);
  const double sigma_before = std::sqrt(s.pose.covariance_enu(1, 1));
  // A pair with no tracks fails: the position coasts at the last velocity, its sigma grows.
  a.clear();
  b.clear();
  s = odo.frame(11 * kStep, a, b, *cam, level(), 100);
  ASSERT_TRUE(s.delta);
  EXPECT_FALSE(s.delta->valid);
  EXPECT_EQ(s.pose.reason.rfind("coasting: ", 0), 0u) << s.pose.reason;
  EXPECT_NEAR(s.pose.north_m - 4000000, 11.0, 0.1);
  EXPECT_GT(std::sqrt(s.pose.covariance_enu(1, 1)), sigma_before);
  EXPECT_EQ(odo.failed(), 1);
}

TEST(AnchoredOdometry, AFixReanchorsAtTheNextFrameCarriedForwardToIt) {
  const auto cam = camera();
  AnchoredOdometryOptions o;
  o.height_smoothing_s = 0;
  AnchoredOdometry odo(o, "test");
  std::vector<cv::Point2f> a, b;
  odo.frame(0, a, b, *cam, level(), 100);
  for (int k = 1; k <= 3; ++k) {
    tracks(*cam, {0, (k - 1) * 1.0, 100}, {0, k * 1.0, 100}, a, b);
    odo.frame(k * kStep, a, b, *cam, level(), 100);
  }
  // A fix from half a frame ago: taken at the next frame, moved by half a step north.
  const geo::UtmCoord there{600000, 5000000, 32, true};
  EXPECT_TRUE(odo.add_fix(3 * kStep + kStep / 2, fix_at(there, 2.0)));
  tracks(*cam, {0, 3.0, 100}, {0, 4.0, 100}, a, b);
  const AnchoredOdometry::Step s = odo.frame(4 * kStep, a, b, *cam, level(), 100);
  EXPECT_EQ(s.pose.utm_zone, 32);
  EXPECT_NEAR(s.pose.north_m - 5000000, 0.5, 0.05);
  EXPECT_NEAR(std::sqrt(s.pose.covariance_enu(0, 0)), 2.0, 0.05);
}

TEST(AnchoredOdometry, RefusesPoorFixesAndWithoutReanchorKeepsTheFirst) {
  AnchoredOdometryOptions o;
  o.max_gnss_sigma_m = 5;
  AnchoredOdometry odo(o, "test");
  EXPECT_FALSE(odo.add_fix(0, fix_at({500000, 4000000, 33, true}, 8.0)));
  EXPECT_TRUE(odo.add_fix(0, fix_at({500000, 4000000, 33, true}, 0.0)));  // sigma unknown: good
  o.reanchor = false;
  AnchoredOdometry once(o, "test");
  EXPECT_TRUE(once.add_fix(0, fix_at({500000, 4000000, 33, true}, 1.0)));
  EXPECT_FALSE(once.add_fix(1, fix_at({500000, 4000000, 33, true}, 1.0)));
}

TEST(AnchoredOdometry, WithoutAFixItSaysItIsInALocalFrame) {
  const auto cam = camera();
  AnchoredOdometry odo(AnchoredOdometryOptions{}, "test");
  std::vector<cv::Point2f> a, b;
  const AnchoredOdometry::Step s = odo.frame(0, a, b, *cam, level(), 100);
  EXPECT_EQ(s.pose.utm_zone, 0);
  EXPECT_EQ(s.pose.reason, "not anchored: local frame");
}

TEST(AnchoredOdometry, TheNaiveReferenceReusesItsLastStepOnAFailedPair) {
  const auto cam = camera();
  AnchoredOdometryOptions o;
  o.method = "naive";
  AnchoredOdometry odo(o, "test");
  odo.add_fix(0, fix_at({500000, 4000000, 33, true}, 1.0));
  std::vector<cv::Point2f> a, b;
  odo.frame(0, a, b, *cam, level(), 100);
  tracks(*cam, {0, 0, 100}, {0, 2.0, 100}, a, b);
  AnchoredOdometry::Step s = odo.frame(kStep, a, b, *cam, level(), 100);
  ASSERT_TRUE(s.delta && s.delta->valid) << s.delta->reason;
  const double after_one = s.pose.north_m - 4000000;
  EXPECT_NEAR(after_one, 2.0, 0.05);
  a.clear();
  b.clear();
  s = odo.frame(2 * kStep, a, b, *cam, level(), 100);
  EXPECT_FALSE(s.delta->valid);
  EXPECT_NEAR(s.pose.north_m - 4000000, 2 * after_one, 1e-6);
}

}  // namespace
}  // namespace skyfix
