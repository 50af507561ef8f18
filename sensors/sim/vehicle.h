// A multirotor flown from commands, for simulation in a closed loop (the vehicle_sim node):
// where a follower's setpoints take the vehicle whose camera localizes it.
//
// The autopilot tracks velocity: v_cmd = v_sp + k_p (p_sp - p), limited to max_speed_mps
// (horizontal) and max_climb_mps (vertical); the vehicle's velocity follows v_cmd as a
// first-order lag of time constant tau, with its acceleration limited to max_accel_mps2. Yaw
// turns toward the command at no more than max_yaw_rate_deg_s. Attitude is the multirotor's of
// trajectory.h (body -z along the thrust), so the camera tilts as the vehicle accelerates.
// Hold: hover where the vehicle was when the hold began. A command stamped earlier than now
// has its position carried forward by its velocity.
//
// World frame: local ENU in metres on the map's plane (z = 0 is the ground), as trajectory.h.
#pragma once

#include <Eigen/Core>

#include "skyfix/sensors/sim/trajectory.h"

namespace skyfix::sim {

struct VehicleLimits {
  double max_speed_mps = 5;       // horizontal
  double max_climb_mps = 2;       // vertical
  double max_accel_mps2 = 2;
  double position_gain = 0.8;     // k_p, 1/s
  double velocity_tau_s = 0.4;    // the velocity loop's time constant
  double max_yaw_rate_deg_s = 60;
  template <class O>
  static void declare_fields(Schema<O>& s);
};

struct VehicleCommand {
  bool hold = true;
  Eigen::Vector3d position = Eigen::Vector3d::Constant(NAN);  // ENU; a NaN axis keeps its value
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();         // feed-forward, ENU; NaN: zero
  double yaw_enu = NAN;                                       // NaN: keep the heading
  // When the command was made (the vehicle's clock, s; NaN: now). A position given for an
  // earlier time is carried forward by the velocity, as an autopilot does with a timestamped
  // trajectory setpoint: the command's latency does not become a lag behind a moving target.
  double time_s = NAN;
};

class Multirotor {
 public:
  Multirotor(const Eigen::Vector3d& position, double yaw_enu, const VehicleLimits& limits);

  // The command in force from now on.
  void command(const VehicleCommand& c);
  // Integrates dt seconds.
  void step(double dt);
  // Position, velocity, acceleration, attitude, body rates and specific force now.
  const TrajectoryState& state() const { return s_; }

 private:
  VehicleLimits limits_;
  VehicleCommand cmd_;
  Eigen::Vector3d hold_at_;
  TrajectoryState s_;
};

template <class O>
void VehicleLimits::declare_fields(Schema<O>& s) {
  using T = VehicleLimits;
  s.template param<double>("max_speed_mps", &T::max_speed_mps).range(0.1, 100).unit("m/s").doc("autopilot speed limit");
  s.template param<double>("max_climb_mps", &T::max_climb_mps).range(0.1, 50).unit("m/s").doc("autopilot climb limit");
  s.template param<double>("max_accel_mps2", &T::max_accel_mps2)
      .range(0.1, 50)
      .unit("m/s^2")
      .doc("acceleration limit");
  s.template param<double>("position_gain", &T::position_gain)
      .range(0, 20)
      .unit("1/s")
      .doc("autopilot: velocity per metre of position error");
  s.template param<double>("velocity_tau_s", &T::velocity_tau_s)
      .range(0.01, 10)
      .unit("s")
      .doc("time constant of the autopilot's velocity loop (the lag behind a commanded velocity)");
  s.template param<double>("max_yaw_rate_deg_s", &T::max_yaw_rate_deg_s)
      .range(1, 720)
      .unit("deg/s")
      .doc("turn rate limit");
}

}  // namespace skyfix::sim
