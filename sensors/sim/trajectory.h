// Flight trajectories with exact derivatives, for a simulator whose IMU agrees with its truth.
//
// A flight plan (waypoints, lawnmower survey, Z path, hover) becomes a piecewise-linear path
// flown at constant speed, then convolved in time with a Gaussian of `smoothing_s`. For a
// piecewise-linear p(t) with velocity jumps dv_i at corner times t_i the convolution is
//   a(t) = sum_i dv_i G(t - t_i)            (G: Gaussian pdf, sigma = smoothing_s)
//   v(t) = v_0 + sum_i dv_i Phi(t - t_i)     (Phi: its CDF)
//   p(t) = p_0 + v_0 t + sum_i dv_i Psi(t - t_i),  Psi(x) = x Phi(x) + sigma^2 G(x)
// so position, velocity, acceleration and jerk are closed-form and C-infinity: corners are
// rounded, starts and stops are gentle. Yaw (ENU) is smoothed the same way from its
// per-leg values. Attitude is a multirotor's: body -z (FRD "up") along the thrust a - g,
// body x toward the yaw. Angular rate is the exact derivative of that attitude, taken by a
// fourth-order central difference (error ~1e-12 rad/s).
//
// World frame: local ENU in metres on the map's plane (z = 0 is the ground), flat Earth,
// g = 9.80665 m/s^2 down, no Earth rotation.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

#include "skyfix/core/params/params.h"

namespace skyfix::sim {

constexpr double kGravity = 9.80665;

struct TrajectoryState {
  double t = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_world_body = Eigen::Quaterniond::Identity();  // ENU <- FRD
  Eigen::Vector3d omega_body = Eigen::Vector3d::Zero();              // rad/s, FRD
  Eigen::Vector3d specific_force_body = Eigen::Vector3d::Zero();     // m/s^2, what an accelerometer reads
  double yaw_enu = 0;                                                // rad
};

// R_world_body of a multirotor accelerating at `a` (ENU) and facing `yaw_enu`: body -z along
// the thrust a - g, body x toward the yaw.
Eigen::Matrix3d multirotor_attitude(const Eigen::Vector3d& a, double yaw_enu);

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual double duration() const = 0;
  // Position, velocity, acceleration and ENU yaw with its first two derivatives.
  virtual void kinematics(double t, Eigen::Vector3d& p, Eigen::Vector3d& v, Eigen::Vector3d& a, double& yaw,
                          double& yaw_rate, double& yaw_accel) const = 0;
  // The full state: adds attitude, body rates and specific force.
  TrajectoryState state(double t) const;
  Eigen::Quaterniond attitude(double t) const;
};

// The Gaussian-smoothed piecewise-linear path through `points` (ENU metres) at `speed_mps`,
// pausing `hover_s` at each point (and `start_hover_s` before leaving the first).
class SmoothPath final : public Trajectory {
 public:
  SmoothPath(const std::vector<Eigen::Vector3d>& points, double speed_mps, double smoothing_s, double hover_s = 0,
             double start_hover_s = 0, double end_hover_s = 0, double initial_yaw_enu = M_PI / 2);
  double duration() const override { return duration_; }
  void kinematics(double t, Eigen::Vector3d& p, Eigen::Vector3d& v, Eigen::Vector3d& a, double& yaw, double& yaw_rate,
                  double& yaw_accel) const override;

 private:
  struct Corner {
    double t;
    Eigen::Vector3d dv;
    double dyaw;
  };
  std::vector<Corner> corners_;
  Eigen::Vector3d p0_;
  double yaw0_ = 0, sigma_, duration_ = 0, sigma_yaw_;
};

// A follower holding distance D behind a leader along the leader's heading psi (compass):
// X = X_leader - D [sin psi, cos psi], at the leader's altitude plus `up_offset_m`.
class FollowerTrajectory final : public Trajectory {
 public:
  FollowerTrajectory(std::shared_ptr<const Trajectory> leader, double distance_m, double up_offset_m);
  double duration() const override { return leader_->duration(); }
  void kinematics(double t, Eigen::Vector3d& p, Eigen::Vector3d& v, Eigen::Vector3d& a, double& yaw, double& yaw_rate,
                  double& yaw_accel) const override;

 private:
  std::shared_ptr<const Trajectory> leader_;
  double d_, up_;
};

struct FlightPlanOptions {
  std::string plan = "lawnmower";
  double altitude_m = 100;
  double speed_mps = 10;
  double smoothing_s = 2;
  double start_east_m = 0, start_north_m = 0;  // relative to the map centre
  double heading_deg = 0;                      // survey / Z direction (compass)
  double length_m = 600;                       // lawnmower line length, Z leg length
  double width_m = 400;                        // lawnmower swath / Z width
  double spacing_m = 100;                      // lawnmower line spacing
  double hover_s = 60;                         // hover plan: duration; others: pause at waypoints (0)
  double pause_s = 0;
  std::vector<double> waypoints;               // waypoint plan: flat list e1,n1,u1,e2,n2,u2,...
  double max_duration_s = 0;                   // cut the flight here (0: fly the whole plan)
  std::string start_utc = "2026-06-01T10:00:00Z";  // the dataset's t = 0 (every timestamp is UTC)
  static void declare(Schema<FlightPlanOptions>& s);
  // The path's shape (altitude, speed, smoothing, start, heading, length, width, waypoints):
  // the fields `skyfix simulate` and vehicle_sim share.
  template <class O>
  static void declare_path_fields(Schema<O>& s);
  void validate(std::vector<std::string>& problems) const;
};

template <class O>
void FlightPlanOptions::declare_path_fields(Schema<O>& s) {
  using T = FlightPlanOptions;
  s.template param<double>("altitude_m", &T::altitude_m).range(0.5, 10000).unit("m").doc("height above the ground plane");
  s.template param<double>("speed_mps", &T::speed_mps).range(0.1, 100).unit("m/s").doc("cruise (ground) speed");
  s.template param<double>("smoothing_s", &T::smoothing_s)
      .range(0.05, 60)
      .unit("s")
      .doc("time constant of the Gaussian that rounds corners and eases starts and stops");
  s.template param<double>("start_east_m", &T::start_east_m).unit("m").doc("start point east of the map centre");
  s.template param<double>("start_north_m", &T::start_north_m).unit("m").doc("start point north of the map centre");
  s.template param<double>("heading_deg", &T::heading_deg)
      .range(-360, 360)
      .unit("deg")
      .doc("direction of the survey lines or Z legs (compass); a vehicle flying setpoints: its heading at the start");
  s.template param<double>("length_m", &T::length_m).range(1, 1e6).unit("m").doc("survey line / Z leg length");
  s.template param<double>("width_m", &T::width_m).range(0, 1e6).unit("m").doc("survey / Z width across the lines");
  s.template param<std::vector<double>>("waypoints", &T::waypoints)
      .doc("waypoint plan: east, north, up triples (m, relative to the map centre's ground)");
}

std::shared_ptr<const Trajectory> make_flight(const FlightPlanOptions& options);

}  // namespace skyfix::sim
