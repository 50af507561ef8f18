#include "skyfix/sensors/sim/vehicle.h"

#include <algorithm>
#include <cmath>

namespace skyfix::sim {
namespace {

Eigen::Vector3d limited(const Eigen::Vector3d& v, double horizontal, double vertical) {
  Eigen::Vector3d o = v;
  const double h = o.head<2>().norm();
  if (h > horizontal) o.head<2>() *= horizontal / h;
  o.z() = std::clamp(o.z(), -vertical, vertical);
  return o;
}

double wrap(double a) { return std::remainder(a, 2 * M_PI); }

}  // namespace

Multirotor::Multirotor(const Eigen::Vector3d& position, double yaw_enu, const VehicleLimits& limits)
    : limits_(limits), hold_at_(position) {
  s_.p = position;
  s_.yaw_enu = yaw_enu;
  s_.q_world_body = Eigen::Quaterniond(multirotor_attitude(s_.a, yaw_enu));
  s_.specific_force_body = s_.q_world_body.conjugate() * Eigen::Vector3d(0, 0, kGravity);
}

void Multirotor::command(const VehicleCommand& c) {
  if (c.hold && !cmd_.hold) hold_at_ = s_.p;  // hover where the hold began
  cmd_ = c;
}

void Multirotor::step(double dt) {
  if (dt <= 0) return;
  Eigen::Vector3d target = cmd_.hold ? hold_at_ : cmd_.position;
  Eigen::Vector3d ff = cmd_.hold ? Eigen::Vector3d::Zero() : cmd_.velocity;
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(ff[a])) ff[a] = 0;
    if (!cmd_.hold && std::isfinite(cmd_.time_s)) target[a] += ff[a] * (s_.t - cmd_.time_s);
    if (!std::isfinite(target[a])) target[a] = s_.p[a];
  }
  const Eigen::Vector3d v_cmd =
      limited(ff + limits_.position_gain * (target - s_.p), limits_.max_speed_mps, limits_.max_climb_mps);
  Eigen::Vector3d a = (v_cmd - s_.v) / std::max(limits_.velocity_tau_s, dt);
  if (a.norm() > limits_.max_accel_mps2) a *= limits_.max_accel_mps2 / a.norm();

  const Eigen::Quaterniond q0 = s_.q_world_body;
  s_.p += s_.v * dt + 0.5 * a * dt * dt;
  s_.v += a * dt;
  s_.a = a;
  if (!cmd_.hold && std::isfinite(cmd_.yaw_enu)) {
    const double max_turn = limits_.max_yaw_rate_deg_s * M_PI / 180 * dt;
    s_.yaw_enu = wrap(s_.yaw_enu + std::clamp(wrap(cmd_.yaw_enu - s_.yaw_enu), -max_turn, max_turn));
  }
  s_.t += dt;
  s_.q_world_body = Eigen::Quaterniond(multirotor_attitude(s_.a, s_.yaw_enu));
  // Body rate over the step: q1 = q0 exp(omega dt / 2).
  const Eigen::AngleAxisd d(q0.conjugate() * s_.q_world_body);
  s_.omega_body = d.axis() * d.angle() / dt;
  s_.specific_force_body = s_.q_world_body.conjugate() * (s_.a + Eigen::Vector3d(0, 0, kGravity));
}

}  // namespace skyfix::sim
