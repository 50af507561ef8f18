#include "skyfix/estimators/evaluation/curve_alignment.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace skyfix {
namespace {

Eigen::Vector3d closest_on_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  const double n = d.squaredNorm();
  const double u = n > 0 ? std::clamp((p - a).dot(d) / n, 0.0, 1.0) : 0.0;
  return a + u * d;
}

// The segments of a polyline in a uniform 3D grid: the closest point of the curve to a query,
// searching rings of cells outwards until no nearer segment can be left.
class PolylineIndex {
 public:
  explicit PolylineIndex(const std::vector<Eigen::Vector3d>& c) : c_(c) {
    Eigen::Vector3d lo = c[0], hi = c[0];
    for (const auto& p : c) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    cell_ = std::max(1e-3, (hi - lo).maxCoeff() / 64);
    for (std::size_t s = 0; s + 1 < c.size(); ++s) {
      const Eigen::Vector3i a = key(c[s].cwiseMin(c[s + 1])), b = key(c[s].cwiseMax(c[s + 1]));
      for (int x = a.x(); x <= b.x(); ++x)
        for (int y = a.y(); y <= b.y(); ++y)
          for (int z = a.z(); z <= b.z(); ++z) grid_[hash({x, y, z})].push_back(static_cast<int>(s));
    }
  }

  Eigen::Vector3d closest(const Eigen::Vector3d& p) const {
    if (c_.size() == 1) return c_[0];
    const Eigen::Vector3i k = key(p);
    double best = INFINITY;
    Eigen::Vector3d out = c_[0];
    for (int r = 0; r <= 8; ++r) {
      for (int x = -r; x <= r; ++x)
        for (int y = -r; y <= r; ++y)
          for (int z = -r; z <= r; ++z) {
            if (std::max({std::abs(x), std::abs(y), std::abs(z)}) != r) continue;
            const auto it = grid_.find(hash({k.x() + x, k.y() + y, k.z() + z}));
            if (it == grid_.end()) continue;
            for (int s : it->second) {
              const Eigen::Vector3d q = closest_on_segment(p, c_[s], c_[s + 1]);
              const double d = (q - p).squaredNorm();
              if (d < best) best = d, out = q;
            }
          }
      // Every segment within r cells has been seen: nothing unseen is nearer than r * cell.
      if (best <= (r * cell_) * (r * cell_)) return out;
    }
    for (std::size_t s = 0; s + 1 < c_.size(); ++s) {  // far from the curve: every segment
      const Eigen::Vector3d q = closest_on_segment(p, c_[s], c_[s + 1]);
      const double d = (q - p).squaredNorm();
      if (d < best) best = d, out = q;
    }
    return out;
  }

 private:
  Eigen::Vector3i key(const Eigen::Vector3d& p) const { return (p / cell_).array().floor().cast<int>(); }
  static long long hash(const Eigen::Vector3i& k) {
    return (static_cast<long long>(k.x()) * 73856093LL) ^ (static_cast<long long>(k.y()) * 19349663LL) ^
           (static_cast<long long>(k.z()) * 83492791LL);
  }
  const std::vector<Eigen::Vector3d>& c_;
  double cell_ = 1;
  std::unordered_map<long long, std::vector<int>> grid_;
};

Eigen::Matrix4d similarity(double s, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 3>(0, 0) = s * R;
  T.block<3, 1>(0, 3) = t;
  return T;
}

// Trimmed ICP from T; returns the trimmed mean squared distance.
double icp(const std::vector<Eigen::Vector3d>& pts, const PolylineIndex& index, const CurveAlignmentOptions& o,
           Eigen::Matrix4d& T) {
  const std::size_t n = pts.size();
  const auto keep = std::max<std::size_t>(3, static_cast<std::size_t>(o.trim * static_cast<double>(n)));
  std::vector<Eigen::Vector3d> q(n);
  std::vector<double> d(n);
  std::vector<std::size_t> order(n);
  double cost = INFINITY;
  for (int it = 0; it < o.iterations; ++it) {
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d p = (T * pts[k].homogeneous()).head<3>();
      q[k] = index.closest(p);
      d[k] = (q[k] - p).squaredNorm();
    }
    std::iota(order.begin(), order.end(), 0);
    std::nth_element(order.begin(), order.begin() + (keep - 1), order.end(),
                     [&](std::size_t a, std::size_t b) { return d[a] < d[b]; });
    Eigen::Matrix3Xd from(3, keep), to(3, keep);
    double c = 0;
    for (std::size_t k = 0; k < keep; ++k) from.col(k) = pts[order[k]], to.col(k) = q[order[k]], c += d[order[k]];
    c /= static_cast<double>(keep);
    Eigen::Matrix4d next = Eigen::umeyama(from, to, o.scale);
    const double change = (next - T).norm() / std::max(1e-12, T.norm());
    T = next;
    cost = c;
    if (change < 1e-9) break;
  }
  return cost;
}

}  // namespace

double distance_to_polyline(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& curve) {
  if (curve.empty()) return NAN;
  if (curve.size() == 1) return (p - curve[0]).norm();
  double best = INFINITY;
  for (std::size_t s = 0; s + 1 < curve.size(); ++s)
    best = std::min(best, (closest_on_segment(p, curve[s], curve[s + 1]) - p).squaredNorm());
  return std::sqrt(best);
}

CurveAlignment align_to_curve(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& curve,
                              const Eigen::Vector3d& up, const CurveAlignmentOptions& o) {
  CurveAlignment out;
  if (points.size() < 3 || curve.size() < 2 || !(up.norm() > 0)) return out;
  const PolylineIndex index(curve);
  std::vector<Eigen::Vector3d> sample;
  const std::size_t step = std::max<std::size_t>(1, points.size() / std::max(1, o.sample));
  for (std::size_t k = 0; k < points.size(); k += step) sample.push_back(points[k]);

  // Level: the points' up onto +z.
  const Eigen::Matrix3d level =
      Eigen::Quaterniond::FromTwoVectors(up.normalized(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  auto spread = [](const std::vector<Eigen::Vector3d>& v, const Eigen::Matrix3d& R, Eigen::Vector3d* mean) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (const auto& p : v) m += R * p;
    m /= static_cast<double>(v.size());
    double s = 0;
    for (const auto& p : v) s += (R * p - m).head<2>().squaredNorm();
    *mean = m;
    return std::sqrt(s / v.size());
  };
  Eigen::Vector3d mp, mc;
  const double sp = spread(sample, level, &mp), sc = spread(curve, Eigen::Matrix3d::Identity(), &mc);
  const double s0 = o.scale && sp > 0 ? sc / sp : 1.0;

  // Every start briefly, on a few points; the three best to convergence on the sample.
  std::vector<Eigen::Vector3d> few;
  for (std::size_t k = 0; k < sample.size(); k += std::max<std::size_t>(1, sample.size() / 300))
    few.push_back(sample[k]);
  CurveAlignmentOptions brief = o;
  brief.iterations = 15;
  std::vector<std::pair<double, Eigen::Matrix4d>> starts;
  for (int y = 0; y < o.yaw_starts; ++y) {
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(2 * M_PI * y / o.yaw_starts, Eigen::Vector3d::UnitZ()).toRotationMatrix() * level;
    for (double f : o.scale ? std::vector<double>{0.8, 1.0, 1.25} : std::vector<double>{1.0}) {
      const double s = s0 * f;
      Eigen::Vector3d m = Eigen::Vector3d::Zero();
      for (const auto& p : few) m += R * p;
      m /= static_cast<double>(few.size());
      Eigen::Matrix4d T = similarity(s, R, mc - s * m);
      const double c = icp(few, index, brief, T);
      starts.emplace_back(c, T);
    }
  }
  std::sort(starts.begin(), starts.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  double best = INFINITY;
  Eigen::Matrix4d best_T = Eigen::Matrix4d::Identity();
  for (std::size_t k = 0; k < std::min<std::size_t>(3, starts.size()); ++k) {
    Eigen::Matrix4d T = starts[k].second;
    const double c = icp(sample, index, o, T);
    if (c < best) best = c, best_T = T;
  }
  // The last fit on every point, then the exact distances.
  CurveAlignmentOptions last = o;
  last.iterations = 30;
  icp(points, index, last, best_T);
  out.transform = best_T;
  out.scale = best_T.block<3, 1>(0, 0).norm();
  out.distances_m.reserve(points.size());
  for (const auto& p : points) out.distances_m.push_back(distance_to_polyline(out.apply(p), curve));
  std::vector<double> d = out.distances_m;
  std::sort(d.begin(), d.end());
  auto pct = [&](double q) { return d[static_cast<std::size_t>(q * (d.size() - 1) + 0.5)]; };
  out.median_m = pct(0.5);
  out.p90_m = pct(0.9);
  out.max_m = d.back();
  out.mean_m = std::accumulate(d.begin(), d.end(), 0.0) / static_cast<double>(d.size());
  out.ok = true;
  return out;
}

}  // namespace skyfix
