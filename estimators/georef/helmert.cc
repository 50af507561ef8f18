#include "skyfix/estimators/georef/helmert.h"

#include <ceres/ceres.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <cmath>
#include <iomanip>
#include <sstream>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"

namespace skyfix {
namespace {

template <class T>
void rotate_opk(const T* a, const T* x, T* out) {
  using std::cos;
  using std::sin;
  const T co = cos(a[0]), so = sin(a[0]), cp = cos(a[1]), sp = sin(a[1]), ck = cos(a[2]), sk = sin(a[2]);
  // Rx
  const T x1[3] = {x[0], co * x[1] - so * x[2], so * x[1] + co * x[2]};
  // Ry
  const T x2[3] = {cp * x1[0] + sp * x1[2], x1[1], -sp * x1[0] + cp * x1[2]};
  // Rz
  out[0] = ck * x2[0] - sk * x2[1];
  out[1] = sk * x2[0] + ck * x2[1];
  out[2] = x2[2];
}

struct PointResidual {
  Eigen::Vector3d x, y;  // reduced to their centroids
  template <class T>
  bool operator()(const T* delta, const T* angles, const T* scale, T* r) const {
    const T xs[3] = {T(x.x()), T(x.y()), T(x.z())};
    T rx[3];
    rotate_opk(angles, xs, rx);
    for (int k = 0; k < 3; ++k) r[k] = T(y[k]) - (delta[k] + scale[0] * rx[k]);
    return true;
  }
};

Eigen::Vector3d centroid(const std::vector<Eigen::Vector3d>& p) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& x : p) c += x;
  return c / static_cast<double>(p.size());
}

struct Solved {
  double delta[3], angles[3], scale;
  int iterations;
};

// One residual block per point pair, on the parameters held in `s` (which must outlive `p`).
void add_points(ceres::Problem& p, const std::vector<Eigen::Vector3d>& xr, const std::vector<Eigen::Vector3d>& yr,
                Solved& s, const std::string& loss, double loss_scale) {
  for (std::size_t i = 0; i < xr.size(); ++i) {
    ceres::LossFunction* l = nullptr;
    if (loss == "huber") l = new ceres::HuberLoss(loss_scale);
    if (loss == "cauchy") l = new ceres::CauchyLoss(loss_scale);
    p.AddResidualBlock(new ceres::AutoDiffCostFunction<PointResidual, 3, 3, 3, 1>(new PointResidual{xr[i], yr[i]}), l,
                       s.delta, s.angles, &s.scale);
  }
}

Solved solve(const std::vector<Eigen::Vector3d>& xr, const std::vector<Eigen::Vector3d>& yr, Solved init,
             const std::string& loss, double loss_scale) {
  Solved s = init;
  ceres::Problem problem;
  add_points(problem, xr, yr, s, loss, loss_scale);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.function_tolerance = 1e-15;
  so.parameter_tolerance = 1e-15;
  so.gradient_tolerance = 1e-15;
  so.max_num_iterations = 100;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  s.iterations = static_cast<int>(summary.iterations.size());
  return s;
}

}  // namespace

Eigen::Matrix3d rotation_from_opk(const Eigen::Vector3d& a) {
  return (Eigen::AngleAxisd(a.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(a.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(a.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d opk_from_rotation(const Eigen::Matrix3d& r) {
  // R = Rz(k) Ry(p) Rx(o): r20 = -sin p, r21 = cos p sin o, r22 = cos p cos o, r10 = sin k cos p, r00 = cos k cos p
  const double phi = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  return {std::atan2(r(2, 1), r(2, 2)), phi, std::atan2(r(1, 0), r(0, 0))};
}

HelmertResult fit_helmert(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to,
                          const HelmertOptions& o) {
  if (from.size() != to.size())
    throw Error("helmert: " + std::to_string(from.size()) + " points to transform but " + std::to_string(to.size()) +
                " targets; the two sets must pair up");
  const std::size_t n = from.size();
  if (n < 3) throw Error("helmert: " + std::to_string(n) + " point pairs; 7 parameters need at least 3");
  if (o.loss != "none" && o.loss != "huber" && o.loss != "cauchy")
    throw Error("helmert: loss '" + o.loss + "': use none, huber or cauchy");
  HelmertResult h;
  h.centroid_from = centroid(from);
  h.centroid_to = centroid(to);
  std::vector<Eigen::Vector3d> xr(n), yr(n);
  Eigen::Matrix3Xd X(3, n), Y(3, n);
  for (std::size_t i = 0; i < n; ++i) {
    xr[i] = from[i] - h.centroid_from;
    yr[i] = to[i] - h.centroid_to;
    X.col(i) = xr[i];
    Y.col(i) = yr[i];
  }
  // Collinear (or coincident) points leave a rotation free.
  Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(X);
  const auto sv = svd.singularValues();
  if (sv(0) <= 0 || sv(1) < 1e-9 * sv(0))
    throw Error(
        "helmert: the points to transform are collinear (or all at one place): the rotation about their line "
        "is undetermined; add points off the line");
  // Closed-form start (Umeyama 1991), then least squares.
  const Eigen::Matrix4d u = Eigen::umeyama(X, Y, true);
  const double s0 = u.block<3, 1>(0, 0).norm();
  Solved init{};
  const Eigen::Vector3d a0 = opk_from_rotation(u.block<3, 3>(0, 0) / s0);
  for (int k = 0; k < 3; ++k) {
    init.delta[k] = u(k, 3);
    init.angles[k] = a0[k];
  }
  init.scale = s0;
  Solved s = solve(xr, yr, init, "none", 0);
  auto ssr_of = [&](const Solved& v, std::vector<Eigen::Vector3d>* res) {
    double ssr = 0;
    for (std::size_t i = 0; i < n; ++i) {
      double r[3];
      PointResidual{xr[i], yr[i]}(v.delta, v.angles, &v.scale, r);
      const Eigen::Vector3d e(r[0], r[1], r[2]);
      if (res) res->push_back(e);
      ssr += e.squaredNorm();
    }
    return ssr;
  };
  const int dof = static_cast<int>(3 * n) - 7;
  double sigma0 = dof > 0 ? std::sqrt(ssr_of(s, nullptr) / dof) : 0;
  // Robust: the loss scale from the residuals' median absolute deviation (an outlier inflates
  // a plain sigma0), refined over a few rounds as the fit moves off the outliers.
  auto mad_sigma = [&](const Solved& v) {
    std::vector<Eigen::Vector3d> res;
    ssr_of(v, &res);
    std::vector<double> a;
    for (const auto& e : res)
      for (int k = 0; k < 3; ++k) a.push_back(std::fabs(e[k]));
    std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
    return 1.4826 * a[a.size() / 2];
  };
  if (o.loss != "none" && sigma0 > 0)
    for (int round = 0; round < 4; ++round) {
      sigma0 = std::max(mad_sigma(s), 1e-12);
      s = solve(xr, yr, s, o.loss, o.robust_scale * sigma0);
    }

  // Covariance at the solution (with the loss, when robust).
  Solved final_s = s;
  {
    ceres::Problem p;
    add_points(p, xr, yr, final_s, o.loss, o.robust_scale * sigma0);
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    ceres::Covariance cov(co);
    const std::vector<const double*> blocks = {final_s.delta, final_s.angles, &final_s.scale};
    std::vector<std::pair<const double*, const double*>> pairs;
    for (auto* a : blocks)
      for (auto* b : blocks) pairs.emplace_back(a, b);
    if (!cov.Compute(pairs, &p))
      throw Error("helmert: the covariance cannot be computed (the geometry does not determine all 7 parameters)");
    Eigen::Matrix<double, 7, 7, Eigen::RowMajor> c;
    cov.GetCovarianceMatrix(blocks, c.data());
    h.covariance = c;
  }
  std::vector<Eigen::Vector3d> res;
  const double ssr = ssr_of(final_s, &res);
  h.sigma0_m = dof > 0 ? std::sqrt(ssr / dof) : 0;
  h.residual_rms_m = std::sqrt(ssr / (3.0 * n));
  if (o.loss != "none") {
    // sigma0 and the RMS of the points the loss kept (an outlier would inflate both).
    double ssr_in = 0;
    int n_in = 0;
    for (const auto& e : res)
      if (e.cwiseAbs().maxCoeff() <= o.outlier_sigma * sigma0) ssr_in += e.squaredNorm(), ++n_in;
    if (3 * n_in > 7) {
      h.sigma0_m = std::sqrt(ssr_in / (3 * n_in - 7));
      h.residual_rms_m = std::sqrt(ssr_in / (3.0 * n_in));
    }
  }
  const double var = o.prior_sigma_m > 0 ? o.prior_sigma_m * o.prior_sigma_m : h.sigma0_m * h.sigma0_m;
  h.covariance *= var;
  h.angles_rad = Eigen::Vector3d(final_s.angles[0], final_s.angles[1], final_s.angles[2]);
  h.rotation = rotation_from_opk(h.angles_rad);
  h.scale = final_s.scale;
  const Eigen::Vector3d delta(final_s.delta[0], final_s.delta[1], final_s.delta[2]);
  h.shift_at_centroid = delta + h.centroid_to - h.centroid_from;
  h.translation = h.centroid_to + delta - h.scale * (h.rotation * h.centroid_from);
  for (int k = 0; k < 3; ++k) {
    h.sigma_translation_m[k] = std::sqrt(h.covariance(k, k));
    h.sigma_angles_rad[k] = std::sqrt(h.covariance(3 + k, 3 + k));
  }
  h.sigma_scale = std::sqrt(h.covariance(6, 6));
  h.residuals = res;
  for (const auto& e : res)
    h.outlier.push_back(h.sigma0_m > 0 && e.cwiseAbs().maxCoeff() > o.outlier_sigma * h.sigma0_m);
  h.iterations = final_s.iterations;
  return h;
}

namespace {
constexpr double kArcsec = 180.0 / M_PI * 3600.0;
}  // namespace

std::string helmert_report(const HelmertResult& h, const std::vector<std::string>& names) {
  std::ostringstream s;
  const char* axis[3] = {"x", "y", "z"};
  s << "Helmert transform, " << h.residuals.size() << " points: to = T + s R from\n";
  for (int k = 0; k < 3; ++k)
    s << "  shift " << axis[k] << " at the centroid  " << std::setw(12) << format_fixed(h.shift_at_centroid[k], 4) << " m  +- "
      << format_fixed(h.sigma_translation_m[k], 4) << " m\n";
  const char* ang[3] = {"omega (about x)", "phi (about y)  ", "kappa (about z)"};
  for (int k = 0; k < 3; ++k)
    s << "  " << ang[k] << "        " << std::setw(12) << format_fixed(h.angles_rad[k] * kArcsec, 2) << " arcsec  +- "
      << format_fixed(h.sigma_angles_rad[k] * kArcsec, 2) << " arcsec\n";
  s << "  scale                  " << std::setw(12) << format_fixed((h.scale - 1) * 1e6, 1) << " ppm     +- "
    << format_fixed(h.sigma_scale * 1e6, 1) << " ppm\n";
  s << "  T (full translation)   " << format_fixed(h.translation.x(), 4) << ", " << format_fixed(h.translation.y(), 4) << ", "
    << format_fixed(h.translation.z(), 4) << " m\n";
  s << "  sigma0 " << format_fixed(h.sigma0_m, 4) << " m, residual RMS per coordinate " << format_fixed(h.residual_rms_m, 4) << " m\n";
  s << "  point                      dx        dy        dz       |d|\n";
  for (std::size_t i = 0; i < h.residuals.size(); ++i) {
    const auto& e = h.residuals[i];
    std::string name = i < names.size() ? names[i] : std::to_string(i + 1);
    if (name.size() < 20) name.resize(20, ' ');
    s << "  " << name << std::setw(10) << format_fixed(e.x(), 3) << std::setw(10) << format_fixed(e.y(), 3) << std::setw(10)
      << format_fixed(e.z(), 3) << std::setw(10) << format_fixed(e.norm(), 3) << (h.outlier[i] ? "  outlier" : "") << "\n";
  }
  return s.str();
}

std::string helmert_json(const HelmertResult& h, const std::vector<std::string>& names) {
  std::ostringstream s;
  s << std::setprecision(12);
  auto vec = [&](const Eigen::Vector3d& v) {
    std::ostringstream o;
    o << std::setprecision(12) << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
    return o.str();
  };
  s << "{\n  \"points\": " << h.residuals.size() << ",\n  \"translation_m\": " << vec(h.translation)
    << ",\n  \"shift_at_centroid_m\": " << vec(h.shift_at_centroid)
    << ",\n  \"sigma_shift_m\": " << vec(h.sigma_translation_m) << ",\n  \"centroid_from\": " << vec(h.centroid_from)
    << ",\n  \"rotation_omega_phi_kappa_rad\": " << vec(h.angles_rad)
    << ",\n  \"sigma_rotation_rad\": " << vec(h.sigma_angles_rad) << ",\n  \"scale\": " << h.scale
    << ",\n  \"sigma_scale\": " << h.sigma_scale << ",\n  \"sigma0_m\": " << h.sigma0_m
    << ",\n  \"residual_rms_m\": " << h.residual_rms_m << ",\n  \"residuals\": [";
  for (std::size_t i = 0; i < h.residuals.size(); ++i)
    s << (i ? "," : "") << "\n    {\"name\": \"" << json_escape(i < names.size() ? names[i] : std::to_string(i + 1))
      << "\", \"d_m\": " << vec(h.residuals[i]) << ", \"outlier\": " << (h.outlier[i] ? "true" : "false") << "}";
  s << "\n  ]\n}\n";
  return s.str();
}

}  // namespace skyfix
