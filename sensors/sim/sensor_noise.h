// The error models of simulated sensors, one home for the dataset simulator (simulator.h) and
// the vehicle in the loop (vehicle_sim):
//   - GaussMarkov3: per-axis first-order Gauss-Markov errors, e_k = phi e_(k-1) + sqrt(1 - phi^2) n_k,
//     phi = exp(-dt / tau), stationary from the first sample (tau = 0: white, e_k = n_k);
//   - rotation_error: the attitude error as a rotation about world axes (a rotation vector);
//   - VehicleSensorNoise: the vehicle_sim's white errors of attitude, barometer and GNSS.
//
//   GaussMarkov3 gnss({1.5, 1.5, 3}, 30, 0.2);   // sigma per axis, tau s, step s
//   gnss.start(rng);                              // the stationary first value (correlated only)
//   Eigen::Vector3d e = gnss.next(rng);           // one step
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "skyfix/core/params/params.h"
#include "skyfix/sensors/sim/rng.h"

namespace skyfix::sim {

class GaussMarkov3 {
 public:
  // `noise_free`: every value is zero and no number is drawn.
  GaussMarkov3(const Eigen::Vector3d& sigma, double correlation_s, double dt_s, bool noise_free = false);
  void start(Rng& rng);
  const Eigen::Vector3d& next(Rng& rng);
  const Eigen::Vector3d& value() const { return e_; }

 private:
  Eigen::Vector3d sigma_;
  double phi_ = 0, q_ = 1;
  bool white_ = true, noise_free_ = false;
  Eigen::Vector3d e_ = Eigen::Vector3d::Zero();
};

// A rotation by the rotation vector `e` (rad): the error an attitude source adds, err * truth.
Eigen::Quaterniond rotation_error(const Eigen::Vector3d& e);

// White sensor errors of a vehicle in the loop, drawn in this order each step: attitude (3),
// barometer (1), GNSS when due (3: east, north, up at twice the horizontal sigma).
struct VehicleSensorNoise {
  double pixel_noise = 2;           // camera, grey levels
  double attitude_sigma_deg = 0.1;  // per axis
  double baro_sigma_m = 0.1;
  double gnss_sigma_m = 1.5;        // horizontal; vertical twice this
  Eigen::Quaterniond attitude(const Eigen::Quaterniond& q_world_body, Rng& rng) const;
  double baro(double height_m, Rng& rng) const { return height_m + rng.normal(0, baro_sigma_m); }
  Eigen::Vector3d gnss(const Eigen::Vector3d& p, Rng& rng) const;
  template <class O>
  static void declare_fields(Schema<O>& s);
};

template <class O>
void VehicleSensorNoise::declare_fields(Schema<O>& s) {
  using T = VehicleSensorNoise;
  s.template param<double>("pixel_noise", &T::pixel_noise).range(0, 50).doc("camera noise, grey levels (1-sigma)");
  s.template param<double>("attitude_sigma_deg", &T::attitude_sigma_deg)
      .range(0, 10)
      .unit("deg")
      .doc("attitude output error per axis (1-sigma, white)");
  s.template param<double>("baro_sigma_m", &T::baro_sigma_m).range(0, 10).unit("m").doc("barometer noise (1-sigma)");
  s.template param<double>("gnss_sigma_m", &T::gnss_sigma_m)
      .range(0, 100)
      .unit("m")
      .doc("GNSS horizontal noise (1-sigma)");
}

}  // namespace skyfix::sim
