#include "skyfix/estimators/geometry/single_match_fit.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace skyfix {
namespace {

// p' = s R(theta) p + t, as (s cos, s sin, tx, ty).
struct Similarity {
  double a = 1, b = 0, tx = 0, ty = 0;
  cv::Point2d operator()(const cv::Point2f& p) const { return {a * p.x - b * p.y + tx, b * p.x + a * p.y + ty}; }
  double error(const cv::Point2f& p, const cv::Point2f& q) const {
    const cv::Point2d m = (*this)(p);
    return std::hypot(m.x - q.x, m.y - q.y);
  }
};

// Least squares (Umeyama without reflection) through the pairs `idx`; false when degenerate.
bool least_squares(const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& to,
                   const std::vector<int>& idx, Similarity& s) {
  if (idx.size() < 2) return false;
  double mx = 0, my = 0, nx = 0, ny = 0;
  for (int i : idx) mx += from[i].x, my += from[i].y, nx += to[i].x, ny += to[i].y;
  const double n = static_cast<double>(idx.size());
  mx /= n, my /= n, nx /= n, ny /= n;
  double sa = 0, sb = 0, ss = 0;
  for (int i : idx) {
    const double ax = from[i].x - mx, ay = from[i].y - my, bx = to[i].x - nx, by = to[i].y - ny;
    sa += ax * bx + ay * by;
    sb += ax * by - ay * bx;
    ss += ax * ax + ay * ay;
  }
  if (!(ss > 1e-9)) return false;
  s.a = sa / ss, s.b = sb / ss;
  s.tx = nx - (s.a * mx - s.b * my);
  s.ty = ny - (s.b * mx + s.a * my);
  return std::isfinite(s.a) && std::isfinite(s.b) && (s.a != 0 || s.b != 0);
}

std::vector<int> within(const Similarity& s, const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& to,
                        double r) {
  std::vector<int> in;
  for (int j = 0; j < static_cast<int>(from.size()); ++j)
    if (s.error(from[j], to[j]) <= r) in.push_back(j);
  return in;
}

}  // namespace

FitResult fit_similarity_from_single_matches(const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& to,
                                             const std::vector<double>& rot, const std::vector<double>& log_scale,
                                             const SingleMatchFitOptions& o) {
  FitResult best;
  best.method_used = "single_match";
  const int n = static_cast<int>(from.size());
  if (n < 2 || to.size() != from.size() || rot.size() != from.size() || log_scale.size() != from.size()) return best;
  const double angle_tol = o.angle_tolerance_deg * M_PI / 180, scale_tol = std::log(o.scale_tolerance);
  // The matches with keypoints, by scale: a hypothesis looks only at those within its window.
  std::vector<int> by_scale;
  for (int i = 0; i < n; ++i)
    if (std::isfinite(rot[i]) && std::isfinite(log_scale[i])) by_scale.push_back(i);
  std::sort(by_scale.begin(), by_scale.end(), [&](int x, int y) { return log_scale[x] < log_scale[y]; });
  std::vector<double> sorted_scale;
  for (int i : by_scale) sorted_scale.push_back(log_scale[i]);
  std::vector<int> agree;
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(rot[i]) || !std::isfinite(log_scale[i])) continue;
    const double s = std::exp(log_scale[i]);
    Similarity h{s * std::cos(rot[i]), s * std::sin(rot[i]), 0, 0};
    const cv::Point2d at = h(from[i]);
    h.tx = to[i].x - at.x, h.ty = to[i].y - at.y;
    agree.clear();
    const auto lo = std::lower_bound(sorted_scale.begin(), sorted_scale.end(), log_scale[i] - scale_tol);
    const auto hi = std::upper_bound(sorted_scale.begin(), sorted_scale.end(), log_scale[i] + scale_tol);
    for (auto it = lo; it != hi; ++it) {
      const int j = by_scale[it - sorted_scale.begin()];
      if (std::abs(std::remainder(rot[j] - rot[i], 2 * M_PI)) > angle_tol) continue;
      const double d = s * std::hypot(from[j].x - from[i].x, from[j].y - from[i].y);
      if (h.error(from[j], to[j]) <= o.threshold_px + o.seed_radius_frac * d) agree.push_back(j);
    }
    if (static_cast<int>(agree.size()) < o.min_consensus) continue;
    Similarity g;
    if (!least_squares(from, to, agree, g)) continue;
    std::vector<int> in = agree;
    for (double k : {4.0, 2.0, 1.0}) {
      std::vector<int> next = within(g, from, to, k * o.threshold_px);
      Similarity refit;
      if (next.size() < 2 || !least_squares(from, to, next, refit)) break;
      g = refit;
      in = std::move(next);
    }
    in = within(g, from, to, o.threshold_px);
    if (static_cast<int>(in.size()) < std::max(o.min_consensus, best.n_inliers + 1)) continue;
    best.ok = true;
    best.n_inliers = static_cast<int>(in.size());
    best.H = cv::Matx33d(g.a, -g.b, g.tx, g.b, g.a, g.ty, 0, 0, 1);
    best.inliers.assign(from.size(), 0);
    for (int j : in) best.inliers[j] = 1;
  }
  return best;
}

std::pair<double, double> keypoint_motion(const cv::KeyPoint& from, const cv::KeyPoint& to) {
  return {from.angle >= 0 && to.angle >= 0 ? (to.angle - from.angle) * M_PI / 180 : NAN,
          from.size > 0 && to.size > 0 ? std::log(to.size / from.size) : NAN};
}

bool keypoints_agree(const cv::Matx33d& H, const cv::Point2f& p, double rot, double log_scale,
                     const SingleMatchFitOptions& o) {
  if (!std::isfinite(rot) || !std::isfinite(log_scale)) return false;
  // The local similarity of H at p: the rotation and scale of its Jacobian.
  const double x = p.x, y = p.y, w = H(2, 0) * x + H(2, 1) * y + H(2, 2);
  if (!(std::abs(w) > 1e-12)) return false;
  const double u = (H(0, 0) * x + H(0, 1) * y + H(0, 2)) / w, v = (H(1, 0) * x + H(1, 1) * y + H(1, 2)) / w;
  const double j00 = (H(0, 0) - u * H(2, 0)) / w, j01 = (H(0, 1) - u * H(2, 1)) / w;
  const double j10 = (H(1, 0) - v * H(2, 0)) / w, j11 = (H(1, 1) - v * H(2, 1)) / w;
  const double det = j00 * j11 - j01 * j10;
  if (!(det > 0)) return false;
  const double phi = std::atan2(j10 - j01, j00 + j11);
  return std::abs(std::remainder(rot - phi, 2 * M_PI)) <= o.angle_tolerance_deg * M_PI / 180 &&
         std::abs(log_scale - 0.5 * std::log(det)) <= std::log(o.scale_tolerance);
}

bool keypoint_angles_known(const std::string& extractor) {
  return extractor == "sift" || extractor == "sift-root" || extractor == "orb" || extractor == "akaze";
}

}  // namespace skyfix
