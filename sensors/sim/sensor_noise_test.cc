// Simulated sensor errors: a Gauss-Markov process keeps its sigma from the first sample and
// correlates as exp(-dt / tau); white noise does not correlate; noise-free draws nothing.
#include <gtest/gtest.h>

#include <cmath>

#include "skyfix/sensors/sim/sensor_noise.h"

namespace skyfix::sim {
namespace {

TEST(GaussMarkov3, IsStationaryWithItsSigmaAndCorrelatesAsExpMinusDtOverTau) {
  const double tau = 2.0, dt = 0.5;
  double sum2 = 0, lag = 0, first2 = 0;
  const int runs = 4000, steps = 10;
  for (int r = 0; r < runs; ++r) {
    Rng rng(r + 1);
    GaussMarkov3 g({2.0, 2.0, 4.0}, tau, dt);
    g.start(rng);
    first2 += g.value().z() * g.value().z();
    double prev = g.value().x();
    for (int k = 0; k < steps; ++k) {
      const double x = g.next(rng).x();
      sum2 += x * x;
      lag += x * prev;
      prev = x;
    }
  }
  const double var = sum2 / (runs * steps);
  EXPECT_NEAR(std::sqrt(var), 2.0, 0.05);
  EXPECT_NEAR(std::sqrt(first2 / runs), 4.0, 0.15);  // stationary from the start
  EXPECT_NEAR(lag / (runs * steps) / var, std::exp(-dt / tau), 0.03);
}

TEST(GaussMarkov3, WhiteNoiseDoesNotCorrelateAndNoiseFreeDrawsNothing) {
  Rng rng(5);
  GaussMarkov3 w({1, 1, 1}, 0, 0.1);
  w.start(rng);
  EXPECT_EQ(w.value(), Eigen::Vector3d::Zero());  // no start value for white noise
  double lag = 0, prev = w.next(rng).y(), var = 0;
  for (int k = 0; k < 20000; ++k) {
    const double y = w.next(rng).y();
    lag += y * prev, var += y * y, prev = y;
  }
  EXPECT_NEAR(lag / var, 0, 0.03);
  Rng a(9), b(9);
  GaussMarkov3 clean({1, 1, 1}, 10, 0.1, true);
  clean.start(a);
  EXPECT_EQ(clean.next(a), Eigen::Vector3d::Zero());
  EXPECT_EQ(a.next(), b.next()) << "noise-free draws no number";
}

TEST(VehicleSensorNoise, AttitudeErrorHasItsSigmaPerAxisAndGnssDoubleVertically) {
  VehicleSensorNoise n;
  n.attitude_sigma_deg = 1.0;
  n.gnss_sigma_m = 2.0;
  Rng rng(3);
  double angle2 = 0, e2 = 0, u2 = 0;
  const int k = 20000;
  for (int i = 0; i < k; ++i) {
    const Eigen::Quaterniond q = n.attitude(Eigen::Quaterniond::Identity(), rng);
    const double a = Eigen::AngleAxisd(q).angle() * 180 / M_PI;
    angle2 += a * a;
    const Eigen::Vector3d p = n.gnss(Eigen::Vector3d::Zero(), rng);
    e2 += p.x() * p.x(), u2 += p.z() * p.z();
  }
  EXPECT_NEAR(std::sqrt(angle2 / k), std::sqrt(3.0), 0.05);  // three axes of 1 deg
  EXPECT_NEAR(std::sqrt(e2 / k), 2.0, 0.05);
  EXPECT_NEAR(std::sqrt(u2 / k), 4.0, 0.1);
}

}  // namespace
}  // namespace skyfix::sim
