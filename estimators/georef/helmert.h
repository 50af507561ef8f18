// The 7-parameter Helmert (similarity) transform between two point sets, by least squares
// (Ceres), with formal errors from the covariance of the estimate.
//
//   HelmertResult h = fit_helmert(from, to);            // to_i ~ T + s R from_i
//   h.apply(x);  h.sigma_translation_m;  h.residual_rms_m;
//
// Parameters: the translation, three rotation angles R = Rz(kappa) Ry(phi) Rx(omega) about the
// x, y and z axes, and the scale s. The solver works in coordinates reduced to each set's
// centroid, so UTM-sized numbers keep their precision and the translation is nearly
// uncorrelated with the rotation:
//   to_i - c_to = delta + s R (from_i - c_from),   T = c_to + delta - s R c_from
// `delta` and its sigma are the shift at the centroid (the figure a surveyor reads); T is the
// full translation for apply().
// Formal errors: the covariance (J^T J)^-1 times sigma0^2, where sigma0^2 is the a posteriori
// variance of unit weight SSR / (3n - 7) (or the a priori sigma^2 when `prior_sigma_m` > 0).
// For n points with independent errors sigma per coordinate, the residual RMS per coordinate
// is about sigma sqrt((3n - 7) / (3n)).
// Robust: a Huber or Cauchy loss of scale `robust_scale` x sigma, sigma from the median
// absolute deviation of the residuals (1.4826 MAD), re-estimated over four rounds; a point
// with a coordinate residual above `outlier_sigma` x sigma is flagged as an outlier, and
// sigma0 and the RMS are then those of the other points.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace skyfix {

struct HelmertOptions {
  std::string loss = "none";  // "none" | "huber" | "cauchy"
  double robust_scale = 2.0;  // x the residuals' robust sigma (1.4826 MAD)
  double prior_sigma_m = 0;   // > 0: the points' known 1-sigma per coordinate
  double outlier_sigma = 3.0;
};

struct HelmertResult {
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();        // T (full, for apply())
  Eigen::Vector3d shift_at_centroid = Eigen::Vector3d::Zero();  // delta + (c_to - c_from)
  Eigen::Vector3d centroid_from = Eigen::Vector3d::Zero(), centroid_to = Eigen::Vector3d::Zero();
  Eigen::Vector3d angles_rad = Eigen::Vector3d::Zero();  // omega, phi, kappa
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  double scale = 1;
  // 1-sigma formal errors and the full covariance, order [delta x y z, omega, phi, kappa, s].
  Eigen::Vector3d sigma_translation_m = Eigen::Vector3d::Zero(), sigma_angles_rad = Eigen::Vector3d::Zero();
  double sigma_scale = 0;
  Eigen::Matrix<double, 7, 7> covariance = Eigen::Matrix<double, 7, 7>::Zero();
  double sigma0_m = 0;                     // a posteriori sigma of unit weight, sqrt(SSR / (3n - 7))
  double residual_rms_m = 0;               // per coordinate, sqrt(SSR / 3n)
  std::vector<Eigen::Vector3d> residuals;  // to_i - apply(from_i)
  std::vector<bool> outlier;
  int iterations = 0;

  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return translation + scale * (rotation * x); }
};

// Throws Error for fewer than 3 points, sets of different sizes, or collinear points (the
// rotation about their line is then undetermined).
HelmertResult fit_helmert(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to,
                          const HelmertOptions& options = {});

// R = Rz(kappa) Ry(phi) Rx(omega), and back.
Eigen::Matrix3d rotation_from_opk(const Eigen::Vector3d& omega_phi_kappa);
Eigen::Vector3d opk_from_rotation(const Eigen::Matrix3d& r);

// A plain-text report: the parameters with their errors, sigma0, RMS and each point's residual.
std::string helmert_report(const HelmertResult& h, const std::vector<std::string>& names);
std::string helmert_json(const HelmertResult& h, const std::vector<std::string>& names);

}  // namespace skyfix
