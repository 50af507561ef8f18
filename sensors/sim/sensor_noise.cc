#include "skyfix/sensors/sim/sensor_noise.h"

#include <cmath>

namespace skyfix::sim {

GaussMarkov3::GaussMarkov3(const Eigen::Vector3d& sigma, double correlation_s, double dt_s, bool noise_free)
    : sigma_(sigma), white_(correlation_s <= 0), noise_free_(noise_free) {
  if (!white_) {
    phi_ = std::exp(-dt_s / correlation_s);
    q_ = std::sqrt(1 - phi_ * phi_);
  }
}

void GaussMarkov3::start(Rng& rng) {
  if (white_) return;
  for (int a = 0; a < 3 && !noise_free_; ++a) e_[a] = rng.normal(0, sigma_[a]);
}

const Eigen::Vector3d& GaussMarkov3::next(Rng& rng) {
  for (int a = 0; a < 3 && !noise_free_; ++a)
    e_[a] = white_ ? rng.normal(0, sigma_[a]) : phi_ * e_[a] + q_ * rng.normal(0, sigma_[a]);
  return e_;
}

Eigen::Quaterniond rotation_error(const Eigen::Vector3d& e) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(e.norm(), e.norm() > 0 ? e.normalized() : Eigen::Vector3d::UnitZ()));
}

Eigen::Quaterniond VehicleSensorNoise::attitude(const Eigen::Quaterniond& q_world_body, Rng& rng) const {
  Eigen::Vector3d e;
  for (int a = 0; a < 3; ++a) e[a] = rng.normal(0, attitude_sigma_deg * M_PI / 180);
  return (rotation_error(e) * q_world_body).normalized();
}

Eigen::Vector3d VehicleSensorNoise::gnss(const Eigen::Vector3d& p, Rng& rng) const {
  // The three draws are arguments of one call, in the order the compiler evaluates them (as
  // vehicle_sim has always drawn them: its recorded trials stay reproducible with this build).
  return p + Eigen::Vector3d(rng.normal(0, gnss_sigma_m), rng.normal(0, gnss_sigma_m), rng.normal(0, 2 * gnss_sigma_m));
}

}  // namespace skyfix::sim
