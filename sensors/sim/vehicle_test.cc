// The simulated multirotor of the closed loop: it reaches a commanded position within its
// limits, hovers on hold, tilts as it accelerates, and carries a late command forward.
#include "skyfix/sensors/sim/vehicle.h"

#include <gtest/gtest.h>

namespace skyfix::sim {
namespace {

Multirotor vehicle(const VehicleLimits& l = {}) { return Multirotor(Eigen::Vector3d(0, 0, 10), M_PI / 2, l); }

}  // namespace

TEST(Multirotor, ReachesACommandedPointWithinItsSpeedAndAccelerationLimits) {
  VehicleLimits l;
  l.max_speed_mps = 3, l.max_accel_mps2 = 2;
  Multirotor m = vehicle(l);
  VehicleCommand c;
  c.hold = false;
  c.position = Eigen::Vector3d(40, 0, 12);
  c.yaw_enu = 0;  // face east
  m.command(c);
  double top_speed = 0, top_accel = 0, top_tilt = 0;
  for (int k = 0; k < 50 * 40; ++k) {
    m.step(0.02);
    top_speed = std::max(top_speed, m.state().v.head<2>().norm());
    top_accel = std::max(top_accel, m.state().a.norm());
    const Eigen::Vector3d down = m.state().q_world_body * Eigen::Vector3d::UnitZ();
    top_tilt = std::max(top_tilt, std::acos(std::clamp(-down.z(), -1.0, 1.0)));
  }
  EXPECT_LT((m.state().p - c.position).norm(), 0.05);
  EXPECT_LE(top_speed, 3 + 1e-9);
  EXPECT_LE(top_accel, 2 + 1e-9);
  EXPECT_NEAR(top_tilt, std::atan(2 / kGravity), 0.01);  // the thrust tilts with the acceleration
  EXPECT_NEAR(m.state().yaw_enu, 0, 1e-6);
}

TEST(Multirotor, HoldHoversWhereTheHoldBegan) {
  Multirotor m = vehicle();
  VehicleCommand go;
  go.hold = false;
  go.position = Eigen::Vector3d(100, 0, 10);
  m.command(go);
  for (int k = 0; k < 150; ++k) m.step(0.02);
  const Eigen::Vector3d at = m.state().p;
  m.command(VehicleCommand{});  // hold
  for (int k = 0; k < 50 * 20; ++k) m.step(0.02);
  EXPECT_LT((m.state().p - at).norm(), 2.5);  // braking from its speed, then back to where it held
  EXPECT_LT(m.state().v.norm(), 0.01);
}

TEST(Multirotor, ACommandMadeEarlierIsCarriedForwardByItsVelocity) {
  // A target moving east at 2 m/s, its commands 0.5 s late: without carrying them forward the
  // vehicle would trail by 1 m.
  Multirotor m = vehicle();
  double t = 0;
  for (int k = 0; k < 50 * 30; ++k, t += 0.02) {
    if (k % 25 == 0) {
      VehicleCommand c;
      c.hold = false;
      c.time_s = t - 0.5;
      c.position = Eigen::Vector3d(2 * (t - 0.5), 0, 10);
      c.velocity = Eigen::Vector3d(2, 0, 0);
      m.command(c);
    }
    m.step(0.02);
  }
  EXPECT_NEAR(m.state().p.x(), 2 * t, 0.05);
}

}  // namespace skyfix::sim
