#include "skyfix/estimators/geometry/robust_fit.h"

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

void RobustFitOptions::declare(Schema<RobustFitOptions>& s) {
  s.param("method", &RobustFitOptions::method)
      .choices({"ransac", "rho", "lmeds", "usac_default", "usac_magsac", "usac_accurate"})
      .doc("robust estimator: OpenCV RANSAC, RHO (PROSAC-based), LMEDS, or USAC (default, MAGSAC++, accurate)");
  s.param("model", &RobustFitOptions::model)
      .choices({"homography", "affine", "similarity"})
      .doc("homography (8 dof), affine (6) or similarity (4: rotation, scale, translation)");
  s.param("threshold_px", &RobustFitOptions::threshold_px).range(0.1, 100).unit("px").doc("inlier reprojection threshold");
  s.param("confidence", &RobustFitOptions::confidence).range(0.5, 0.999999).doc("probability of a correct model");
  s.param("max_iterations", &RobustFitOptions::max_iterations).range(10, 1000000).doc("iteration cap");
  s.param("min_inliers", &RobustFitOptions::min_inliers).range(3, 100000).doc("fewer inliers than this: no model");
}

namespace {
int method_flag(const std::string& m) {
  if (m == "ransac") return cv::RANSAC;
  if (m == "rho") return cv::RHO;
  if (m == "lmeds") return cv::LMEDS;
  if (m == "usac_default") return cv::USAC_DEFAULT;
  if (m == "usac_magsac") return cv::USAC_MAGSAC;
  if (m == "usac_accurate") return cv::USAC_ACCURATE;
  throw Error("unknown robust method '" + m + "'");
}
}  // namespace

FitResult robust_fit_subset(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b,
                            const std::vector<unsigned char>& use, const RobustFitOptions& o) {
  std::vector<std::size_t> idx;
  std::vector<cv::Point2f> fa, fb;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (use.empty() || use[i]) idx.push_back(i), fa.push_back(a[i]), fb.push_back(b[i]);
  FitResult r = robust_fit(fa, fb, o);
  std::vector<unsigned char> mask(a.size(), 0);
  for (std::size_t k = 0; k < idx.size() && k < r.inliers.size(); ++k) mask[idx[k]] = r.inliers[k];
  r.inliers = std::move(mask);
  return r;
}

double transfer_error(const cv::Matx33d& H, const cv::Point2f& a, const cv::Point2f& b) {
  const cv::Vec3d p = H * cv::Vec3d(a.x, a.y, 1);
  return std::hypot(p[0] / p[2] - b.x, p[1] / p[2] - b.y);
}

double f_test_p_value(double rss_simple, double rss_full, int extra, int dof) {
  if (extra <= 0 || extra % 2 || dof <= 0) throw Error("f_test_p_value: extra must be even and positive, dof positive");
  if (!(rss_full < rss_simple)) return 1;
  if (!(rss_full > 0)) return 0;
  // P(F > f) = I_x(dof/2, extra/2) with x = dof / (dof + extra f) = rss_full / rss_simple; for
  // an integer b = extra/2, I_x(a, b) = sum_{j<b} Gamma(a+j) / (Gamma(a) j!) x^a (1-x)^j.
  const double x = rss_full / rss_simple, a = dof / 2.0;
  double p = 0;
  for (int j = 0; j < extra / 2; ++j)
    p += std::exp(a * std::log(x) + j * std::log1p(-x) + std::lgamma(a + j) - std::lgamma(a) - std::lgamma(j + 1.0));
  return std::min(1.0, p);
}

double homography_over_similarity_p(const cv::Matx33d& S, const cv::Matx33d& H, const std::vector<cv::Point2f>& from,
                                    const std::vector<cv::Point2f>& to, const std::vector<unsigned char>& s_in,
                                    const std::vector<unsigned char>& h_in) {
  double rs = 0, rh = 0;
  int n = 0;
  for (std::size_t i = 0; i < from.size() && i < to.size() && i < s_in.size() && i < h_in.size(); ++i)
    if (s_in[i] && h_in[i]) {
      rs += std::pow(transfer_error(S, from[i], to[i]), 2);
      rh += std::pow(transfer_error(H, from[i], to[i]), 2);
      ++n;
    }
  return n < 5 ? 1.0 : f_test_p_value(rs, rh, 4, 2 * n - 8);
}

FitResult robust_fit(const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& to, const RobustFitOptions& o) {
  FitResult r;
  r.inliers.assign(from.size(), 0);
  const std::size_t need = o.model == "homography" ? 4 : o.model == "affine" ? 3 : 2;
  if (from.size() != to.size()) throw Error("robust_fit: point lists differ in length");
  if (from.size() < std::max<std::size_t>(need, static_cast<std::size_t>(o.min_inliers))) return r;
  const int flag = method_flag(o.method);
  const bool usac = o.method.rfind("usac", 0) == 0;
  cv::Mat mask, m;
  r.method_used = o.method;
  try {
    if (o.model == "homography") {
      m = cv::findHomography(from, to, flag, o.threshold_px, mask, o.max_iterations, o.confidence);
    } else {
      cv::Mat a;
      if (o.model == "affine" && usac) {
        cv::UsacParams p;
        p.threshold = o.threshold_px;
        p.confidence = o.confidence;
        p.maxIterations = o.max_iterations;
        if (o.method == "usac_magsac") {
          p.score = cv::SCORE_METHOD_MAGSAC;
          p.loMethod = cv::LOCAL_OPTIM_SIGMA;
        } else if (o.method == "usac_accurate") {
          p.loMethod = cv::LOCAL_OPTIM_GC;
        }
        a = cv::estimateAffine2D(from, to, mask, p);
      } else {
        const int f2 = (flag == cv::LMEDS) ? cv::LMEDS : cv::RANSAC;
        if (f2 == cv::RANSAC && o.method != "ransac") r.method_used = "ransac";
        a = o.model == "affine"
                ? cv::estimateAffine2D(from, to, mask, f2, o.threshold_px, o.max_iterations, o.confidence)
                : cv::estimateAffinePartial2D(from, to, mask, f2, o.threshold_px, o.max_iterations, o.confidence);
      }
      if (!a.empty()) {
        m = cv::Mat::eye(3, 3, CV_64F);
        a.convertTo(a, CV_64F);
        a.copyTo(m.rowRange(0, 2));
      }
    }
  } catch (const cv::Exception&) {
    return r;  // degenerate input (collinear points, ...): no model
  }
  if (m.empty() || mask.empty()) return r;
  m.convertTo(m, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.H(i, j) = m.at<double>(i, j);
  for (std::size_t i = 0; i < from.size(); ++i) {
    r.inliers[i] = mask.at<unsigned char>(static_cast<int>(i)) ? 1 : 0;
    r.n_inliers += r.inliers[i];
  }
  r.ok = r.n_inliers >= o.min_inliers;
  return r;
}

namespace {

// Translation and scale taking points to zero mean and RMS distance sqrt(2).
cv::Matx33d normaliser(const std::vector<cv::Point2f>& p, const std::vector<unsigned char>& use) {
  double mx = 0, my = 0, n = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (use[i]) mx += p[i].x, my += p[i].y, ++n;
  mx /= n, my /= n;
  double r = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (use[i]) r += (p[i].x - mx) * (p[i].x - mx) + (p[i].y - my) * (p[i].y - my);
  const double s = std::sqrt(2.0) / std::max(1e-12, std::sqrt(r / n));
  return {s, 0, -s * mx, 0, s, -s * my, 0, 0, 1};
}

// d(H x)/d(h0..h7) with h8 = 1, at x; also returns the mapped point.
Eigen::Matrix<double, 2, 8> point_jacobian(const cv::Matx33d& H, double x, double y, Eigen::Vector2d& mapped) {
  const double w = H(2, 0) * x + H(2, 1) * y + H(2, 2);
  const double u = (H(0, 0) * x + H(0, 1) * y + H(0, 2)) / w, v = (H(1, 0) * x + H(1, 1) * y + H(1, 2)) / w;
  mapped = {u, v};
  Eigen::Matrix<double, 2, 8> J;
  J << x / w, y / w, 1 / w, 0, 0, 0, -u * x / w, -u * y / w,  //
      0, 0, 0, x / w, y / w, 1 / w, -v * x / w, -v * y / w;
  return J;
}

}  // namespace

Eigen::Matrix2d mapped_point_covariance(const cv::Matx33d& H, const std::vector<cv::Point2f>& from,
                                        const std::vector<cv::Point2f>& to, const std::vector<unsigned char>& inliers,
                                        const cv::Point2d& point) {
  int n = 0;
  for (auto v : inliers) n += v ? 1 : 0;
  if (n < 5) return Eigen::Matrix2d::Constant(NAN);
  const cv::Matx33d Tf = normaliser(from, inliers), Tt = normaliser(to, inliers);
  cv::Matx33d Hn = Tt * H * Tf.inv();
  Hn *= 1.0 / Hn(2, 2);
  Eigen::Matrix<double, 8, 8> JtJ = Eigen::Matrix<double, 8, 8>::Zero();
  double sse = 0;
  for (std::size_t i = 0; i < from.size(); ++i) {
    if (!inliers[i]) continue;
    const cv::Vec3d f = Tf * cv::Vec3d(from[i].x, from[i].y, 1), t = Tt * cv::Vec3d(to[i].x, to[i].y, 1);
    Eigen::Vector2d m;
    const auto J = point_jacobian(Hn, f[0] / f[2], f[1] / f[2], m);
    JtJ += J.transpose() * J;
    sse += (m - Eigen::Vector2d(t[0] / t[2], t[1] / t[2])).squaredNorm();
  }
  const double sigma2 = sse / (2.0 * n - 8);
  const cv::Vec3d p = Tf * cv::Vec3d(point.x, point.y, 1);
  Eigen::Vector2d m;
  const auto Jp = point_jacobian(Hn, p[0] / p[2], p[1] / p[2], m);
  const Eigen::Matrix2d cov_n = sigma2 * Jp * JtJ.ldlt().solve(Jp.transpose());
  const double s = Tt(0, 0);  // normalised = s * pixels
  return cov_n / (s * s);
}

}  // namespace skyfix
