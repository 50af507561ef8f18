#include "skyfix/sensors/gnss/lever_arm.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace skyfix {
namespace {

Eigen::Matrix3d ypr(double yaw, double pitch, double roll) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace

Eigen::Vector3d camera_position(const Eigen::Vector3d& p_antenna_world, const Eigen::Quaterniond& q_world_body,
                                const Eigen::Vector3d& lever_body) {
  return p_antenna_world + q_world_body * lever_body;
}

double lever_arm_error_bound(const Eigen::Vector3d& lever_body, double angle_rad) {
  return 2 * std::sin(std::min(angle_rad, M_PI) / 2) * lever_body.norm();
}

double lever_arm_error_bound_per_axis(const Eigen::Vector3d& lever, double a) {
  // |(dR - I) l| for dR = Rz(y) Ry(p) Rx(r) with |y|, |p|, |r| <= a. The error grows with each
  // angle's magnitude, so the maximum lies on the cube's surface; a fine grid on it is exact
  // to far below a millimetre for angles of a few degrees.
  double best = 0;
  const int n = 24;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      for (int k = 0; k <= n; ++k) {
        if (i != 0 && i != n && j != 0 && j != n && k != 0 && k != n) continue;  // interior
        const double y = a * (2.0 * i / n - 1), p = a * (2.0 * j / n - 1), r = a * (2.0 * k / n - 1);
        best = std::max(best, ((ypr(y, p, r) - Eigen::Matrix3d::Identity()) * lever).norm());
      }
  return best;
}

LeverArmErrorStats lever_arm_error_monte_carlo(const Eigen::Vector3d& lever, double a, int samples,
                                               std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> err(-a, a), any(-M_PI, M_PI), tilt(-0.3, 0.3);
  std::vector<double> e;
  e.reserve(samples);
  LeverArmErrorStats s;
  for (int i = 0; i < samples; ++i) {
    const Eigen::Matrix3d truth = ypr(any(rng), tilt(rng), tilt(rng));
    const Eigen::Matrix3d measured = truth * ypr(err(rng), err(rng), err(rng));
    const double d = ((measured - truth) * lever).norm();
    e.push_back(d);
    s.mean_m += d;
    s.rms_m += d * d;
    s.max_m = std::max(s.max_m, d);
  }
  if (samples > 0) {
    s.mean_m /= samples;
    s.rms_m = std::sqrt(s.rms_m / samples);
    std::sort(e.begin(), e.end());
    s.p95_m = e[static_cast<std::size_t>(0.95 * (samples - 1))];
  }
  return s;
}

}  // namespace skyfix
