#include "skyfix/estimators/evaluation/curve_alignment.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <string>
#include <unordered_map>

#include "skyfix/core/base/strings.h"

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

  // The closest point; `segment` and `u` (when given): it is c[segment] + u (c[segment + 1] - c[segment]).
  Eigen::Vector3d closest(const Eigen::Vector3d& p, int* segment = nullptr, double* u = nullptr) const {
    if (c_.size() == 1) return c_[0];
    const Eigen::Vector3i k = key(p);
    double best = INFINITY;
    int best_s = 0;
    Eigen::Vector3d out = c_[0];
    auto done = [&]() {
      if (segment) *segment = best_s;
      if (u) {
        const Eigen::Vector3d d = c_[best_s + 1] - c_[best_s];
        *u = d.squaredNorm() > 0 ? std::clamp((out - c_[best_s]).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
      }
      return out;
    };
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
              if (d < best) best = d, out = q, best_s = s;
            }
          }
      // Every segment within r cells has been seen: nothing unseen is nearer than r * cell.
      if (best <= (r * cell_) * (r * cell_)) return done();
    }
    for (std::size_t s = 0; s + 1 < c_.size(); ++s) {  // far from the curve: every segment
      const Eigen::Vector3d q = closest_on_segment(p, c_[s], c_[s + 1]);
      const double d = (q - p).squaredNorm();
      if (d < best) best = d, out = q, best_s = static_cast<int>(s);
    }
    return done();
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

// The component-wise median, and the median distance of the points from a centre (horizontal:
// x and y only).
Eigen::Vector3d median_point(const std::vector<Eigen::Vector3d>& v) {
  Eigen::Vector3d m = Eigen::Vector3d::Constant(NAN);
  if (v.empty()) return m;
  std::vector<double> c(v.size());
  for (int i = 0; i < 3; ++i) {
    for (std::size_t k = 0; k < v.size(); ++k) c[k] = v[k][i];
    std::nth_element(c.begin(), c.begin() + c.size() / 2, c.end());
    m[i] = c[c.size() / 2];
  }
  return m;
}

double median_distance(const std::vector<Eigen::Vector3d>& v, const Eigen::Vector3d& centre, bool horizontal) {
  if (v.empty()) return NAN;
  std::vector<double> d;
  for (const auto& p : v) d.push_back(horizontal ? (p - centre).head<2>().norm() : (p - centre).norm());
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

Eigen::Matrix4d similarity(double s, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 3>(0, 0) = s * R;
  T.block<3, 1>(0, 3) = t;
  return T;
}

// Trimmed ICP from T; returns the trimmed mean squared distance. The scale is held within
// [scale_lo, scale_hi]: a similarity ICP against nearest points can always lower its cost by
// shrinking the points onto one spot of the curve, so the spreads' ratio bounds it.
double icp(const std::vector<Eigen::Vector3d>& pts, const PolylineIndex& index, const CurveAlignmentOptions& o,
           Eigen::Matrix4d& T, double scale_lo = 0, double scale_hi = INFINITY) {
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
    const double s = next.block<3, 1>(0, 0).norm();
    if (o.scale && (s < scale_lo || s > scale_hi)) {
      const double c = std::clamp(s, scale_lo, scale_hi);
      const Eigen::Matrix3d R = next.block<3, 3>(0, 0) / s;
      next.block<3, 3>(0, 0) = c * R;
      next.block<3, 1>(0, 3) = to.rowwise().mean() - c * R * from.rowwise().mean();
    }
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
  // Robust: a few wild points (a knot no two rays fix) must not set the scale.
  auto spread = [](const std::vector<Eigen::Vector3d>& v, const Eigen::Matrix3d& R, Eigen::Vector3d* centre) {
    std::vector<Eigen::Vector3d> r;
    for (const auto& p : v) r.push_back(R * p);
    *centre = median_point(r);
    return median_distance(r, *centre, true);
  };
  Eigen::Vector3d mp, mc;
  const double sp = spread(sample, level, &mp), sc = spread(curve, Eigen::Matrix3d::Identity(), &mc);
  const double s0 = o.scale && sp > 0 ? sc / sp : 1.0;
  // The ICP's scale stays within a factor 3 of the spreads' ratio (min_scale and max_scale
  // judge the result; they do not steer it).
  const double lo = s0 / 3, hi = 3 * s0;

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
      std::vector<Eigen::Vector3d> turned;
      for (const auto& p : few) turned.push_back(R * p);
      const Eigen::Vector3d m = median_point(turned);
      Eigen::Matrix4d T = similarity(s, R, mc - s * m);
      const double c = icp(few, index, brief, T, lo, hi);
      starts.emplace_back(c, T);
    }
  }
  std::sort(starts.begin(), starts.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  double best = INFINITY;
  Eigen::Matrix4d best_T = Eigen::Matrix4d::Identity();
  for (std::size_t k = 0; k < std::min<std::size_t>(3, starts.size()); ++k) {
    Eigen::Matrix4d T = starts[k].second;
    const double c = icp(sample, index, o, T, lo, hi);
    if (c < best) best = c, best_T = T;
  }
  // The last fit on every point, then the exact distances.
  CurveAlignmentOptions last = o;
  last.iterations = 30;
  icp(points, index, last, best_T, lo, hi);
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
  std::vector<Eigen::Vector3d> aligned;
  for (const auto& p : points) aligned.push_back(out.apply(p));
  out.why = degenerate_alignment(aligned, curve, out.scale, o);
  out.ok = out.why.empty();
  return out;
}


std::string degenerate_alignment(const std::vector<Eigen::Vector3d>& aligned, const std::vector<Eigen::Vector3d>& curve,
                                 double scale, const CurveAlignmentOptions& o) {
  if (!(scale >= o.min_scale && scale <= o.max_scale))
    return "the alignment's scale " + format_fixed(scale, 4) + " is outside the plausible " + format_fixed(o.min_scale, 3) +
           " to " + format_fixed(o.max_scale, 3);
  const double sp = median_distance(aligned, median_point(aligned), false);
  const double sc = median_distance(curve, median_point(curve), false);
  if (!(sp >= o.collapse_ratio * sc))
    return "the alignment ended on a single point: the aligned trajectory spans " + format_fixed(sp, 3) +
           " m (median distance from its centre) where the reference track spans " + format_fixed(sc, 1) + " m";
  if (!(sp >= o.min_extent_ratio * sc && sp <= o.max_extent_ratio * sc))
    return "the aligned trajectory spans " + format_fixed(sp, 2) + " m (median distance from its centre) where the "
           "reference track spans " + format_fixed(sc, 2) + " m: outside " + format_fixed(o.min_extent_ratio, 2) +
           " to " + format_fixed(o.max_extent_ratio, 1) + " times";
  return "";
}

TimedAlignment align_in_time(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& times_s,
                             const std::vector<Eigen::Vector3d>& curve, const std::vector<double>& curve_times_s,
                             const CurveAlignment& start, const CurveAlignmentOptions& o) {
  TimedAlignment out;
  if (points.size() != times_s.size() || curve.size() != curve_times_s.size() || curve.size() < 2 || !start.ok) {
    out.why = "no time stamps on both, or no curve alignment to start from";
    return out;
  }
  // The track at a time: linear between its two samples around it; false outside or across a gap.
  auto track_at = [&](double t, Eigen::Vector3d* p) {
    const auto hi = std::lower_bound(curve_times_s.begin(), curve_times_s.end(), t);
    if (hi == curve_times_s.begin() || hi == curve_times_s.end()) return false;
    const std::size_t b = static_cast<std::size_t>(hi - curve_times_s.begin()), a = b - 1;
    const double dt = curve_times_s[b] - curve_times_s[a];
    if (dt > o.max_gap_s) return false;
    const double w = (t - curve_times_s[a]) / dt;
    *p = (1 - w) * curve[a] + w * curve[b];
    return true;
  };
  // 1. Each point's time on the track, from where the curve alignment put it.
  const PolylineIndex index(curve);
  std::vector<double> t, tau;
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!std::isfinite(times_s[k])) continue;
    int seg = 0;
    double u = 0;
    index.closest(start.apply(points[k]), &seg, &u);
    t.push_back(times_s[k]);
    tau.push_back((1 - u) * curve_times_s[seg] + u * curve_times_s[seg + 1]);
  }
  if (t.size() < 10) {
    out.why = "fewer than 10 points with a time";
    return out;
  }
  // 2. The clock map tau = rate t + offset: RANSAC over pairs of points, then least squares.
  std::mt19937 rng(1);
  std::uniform_int_distribution<std::size_t> pick(0, t.size() - 1);
  std::size_t best_n = 0;
  double rate = 1, offset = 0;
  for (int it = 0; it < 500; ++it) {
    const std::size_t i = pick(rng), j = pick(rng);
    if (std::abs(t[i] - t[j]) < 1) continue;
    const double r = (tau[j] - tau[i]) / (t[j] - t[i]);
    if (!(r > 0.9 && r < 1.1)) continue;  // clocks that run at the same speed, within 10 %
    const double b = tau[i] - r * t[i];
    std::size_t n = 0;
    for (std::size_t k = 0; k < t.size(); ++k) n += std::abs(r * t[k] + b - tau[k]) < o.time_inlier_s;
    if (n > best_n) best_n = n, rate = r, offset = b;
  }
  if (best_n < t.size() / 4) {
    out.why = "no clock map: the nearest track times of the points follow no line (" + std::to_string(best_n) +
              " of " + std::to_string(t.size()) + " points agree)";
    return out;
  }
  {
    double st = 0, sy = 0, stt = 0, sty = 0, n = 0;
    for (std::size_t k = 0; k < t.size(); ++k)
      if (std::abs(rate * t[k] + offset - tau[k]) < o.time_inlier_s)
        st += t[k], sy += tau[k], stt += t[k] * t[k], sty += t[k] * tau[k], ++n;
    const double den = n * stt - st * st;
    if (den > 0) rate = (n * sty - st * sy) / den, offset = (sy - rate * st) / n;
  }
  // 3. Similarity on the points at the same time, trimmed; then the offset again (+-0.5 s), twice.
  Eigen::Matrix4d T = start.transform;
  auto errors = [&](const Eigen::Matrix4d& M, double off, std::vector<double>* e, std::vector<std::size_t>* at) {
    e->clear();
    if (at) at->clear();
    for (std::size_t k = 0; k < points.size(); ++k) {
      Eigen::Vector3d q;
      if (!std::isfinite(times_s[k]) || !track_at(rate * times_s[k] + off, &q)) continue;
      e->push_back(((M * points[k].homogeneous()).head<3>() - q).norm());
      if (at) at->push_back(k);
    }
  };
  auto median = [](std::vector<double> v) -> double {
    if (v.empty()) return INFINITY;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  std::vector<double> e;
  std::vector<std::size_t> at;
  for (int round = 0; round < 3; ++round) {
    for (int it = 0; it < 4; ++it) {
      errors(T, offset, &e, &at);
      if (e.size() < 10) break;
      std::vector<std::size_t> order(e.size());
      std::iota(order.begin(), order.end(), 0);
      const auto keep = std::max<std::size_t>(3, static_cast<std::size_t>(o.trim * static_cast<double>(e.size())));
      std::nth_element(order.begin(), order.begin() + (keep - 1), order.end(),
                       [&](std::size_t a, std::size_t b) { return e[a] < e[b]; });
      Eigen::Matrix3Xd from(3, keep), to(3, keep);
      for (std::size_t k = 0; k < keep; ++k) {
        const std::size_t i = at[order[k]];
        Eigen::Vector3d q;
        track_at(rate * times_s[i] + offset, &q);
        from.col(k) = points[i], to.col(k) = q;
      }
      T = Eigen::umeyama(from, to, o.scale);
    }
    double best = INFINITY, best_off = offset;
    for (double d = -0.5; d <= 0.5 + 1e-9; d += 0.01) {
      errors(T, offset + d, &e, nullptr);
      const double m = e.size() >= points.size() / 4 ? median(e) : INFINITY;
      if (m < best) best = m, best_off = offset + d;
    }
    offset = best_off;
  }
  out.transform = T;
  out.scale = T.block<3, 1>(0, 0).norm();
  out.rate = rate;
  out.offset_s = offset;
  out.errors_m.assign(points.size(), NAN);
  errors(T, offset, &e, &at);
  for (std::size_t k = 0; k < at.size(); ++k) out.errors_m[at[k]] = e[k];
  if (e.size() < 10) {
    out.why = "fewer than 10 points fall inside the track's time span";
    return out;
  }
  std::sort(e.begin(), e.end());
  auto pct = [&](double q) { return e[static_cast<std::size_t>(q * (e.size() - 1) + 0.5)]; };
  out.matched = static_cast<int>(e.size());
  out.median_m = pct(0.5);
  out.p90_m = pct(0.9);
  out.max_m = e.back();
  out.mean_m = std::accumulate(e.begin(), e.end(), 0.0) / static_cast<double>(e.size());
  std::vector<Eigen::Vector3d> aligned;
  for (const auto& p : points) aligned.push_back((T * p.homogeneous()).head<3>());
  out.why = degenerate_alignment(aligned, curve, out.scale, o);
  out.ok = out.why.empty();
  return out;
}

}  // namespace skyfix
