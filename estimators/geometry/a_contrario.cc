#include "skyfix/estimators/geometry/a_contrario.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace skyfix {
namespace {

double log10_choose(int n, int k) {
  return (std::lgamma(n + 1.0) - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0)) / std::log(10.0);
}

// log10 of the Chernoff-Hoeffding bound on P[Binomial(n, p) >= k]: exp(-n D(k/n || p)), D the
// Kullback-Leibler divergence of Bernoulli laws. An upper bound on the tail (so the NFA errs
// on the side of "not meaningful"), in O(1). At or below the mean: 0.
double log10_binomial_tail(int n, int k, double p) {
  if (k <= 0 || p >= 1 || k <= n * p) return 0;
  if (p <= 0) return -std::numeric_limits<double>::infinity();
  const double a = double(k) / n;
  const double d = a * std::log(a / p) + (a < 1 ? (1 - a) * std::log((1 - a) / (1 - p)) : 0.0);
  return -n * d / std::log(10.0);
}

// A residual of 0 (an exact fit) is held at this: positions are not known better.
constexpr double kMinResidualPx = 0.1;

// log10 NFA of k inliers among n at background probability alpha (see the header).
double nfa_at(int n, int k, int s, int n_out, double tests, double alpha) {
  if (s == 0) return std::log10(std::max(tests, 1.0)) + std::log10(double(n)) + log10_binomial_tail(n, k, alpha);
  return std::log10(std::max(tests, 1.0)) + std::log10(std::max(n_out, 1)) + std::log10(double(n - s)) +
         log10_choose(n, k) + log10_choose(k, s) + (k - s) * std::log10(alpha);
}

// The k-loop of both forms: alpha_of(k, e_k) is the background probability at the k-th residual.
template <class Alpha>
AContrarioResult minimise_nfa(const std::vector<double>& sorted_e, int s, int n_out, double tests, Alpha alpha_of) {
  AContrarioResult best;
  best.log10_nfa = std::numeric_limits<double>::infinity();
  const int n = static_cast<int>(sorted_e.size());
  if (n <= s) return best;
  for (int k = s + 1; k <= n; ++k) {
    const double ek = sorted_e[k - 1];
    if (!std::isfinite(ek)) break;
    const double v = nfa_at(n, k, s, n_out, tests, std::min(1.0, alpha_of(k, std::max(ek, kMinResidualPx))));
    if (v < best.log10_nfa) {
      best.log10_nfa = v;
      best.k = k;
      best.threshold_px = ek;
    }
  }
  return best;
}

std::vector<std::size_t> by_residual(const std::vector<double>& e) {
  std::vector<std::size_t> order(e.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const bool fa = std::isfinite(e[a]), fb = std::isfinite(e[b]);
    return fa != fb ? fa : (fa && e[a] < e[b]);
  });
  return order;
}

}  // namespace

AContrarioResult a_contrario_nfa(std::vector<double> e, int s, int n_out, double area, double tests) {
  if (area <= 0) return minimise_nfa({}, s, n_out, tests, [](int, double) { return 1.0; });
  std::vector<double> sorted;
  for (std::size_t i : by_residual(e)) sorted.push_back(e[i]);
  return minimise_nfa(sorted, s, n_out, tests, [&](int, double ek) { return M_PI * ek * ek / area; });
}

AContrarioResult a_contrario_nfa(const std::vector<double>& e, const std::vector<cv::Point2f>& targets,
                                 const std::vector<cv::Point2f>& predicted, int s, int n_out, double area,
                                 double tests, double floor_log10, const std::vector<unsigned char>& counted,
                                 double agree_probability) {
  const std::size_t n = e.size();
  if (area <= 0 || targets.size() != n || predicted.size() != n || (!counted.empty() && counted.size() != n))
    return minimise_nfa({}, s, n_out, tests, [](int, double) { return 1.0; });
  // Matches not counted take no part in the ranking (an infinite residual is never an inlier)
  // and leave n; their targets still tell where matches land.
  std::vector<double> ranked = e;
  for (std::size_t i = 0; i < counted.size(); ++i)
    if (!counted[i]) ranked[i] = std::numeric_limits<double>::infinity();
  std::vector<std::size_t> order = by_residual(ranked);
  const std::size_t n_counted =
      counted.empty() ? n : n - static_cast<std::size_t>(std::count(counted.begin(), counted.end(), 0));
  order.resize(n_counted);
  std::vector<double> sorted;
  for (std::size_t i : order) sorted.push_back(ranked[i]);
  const double pa = std::clamp(agree_probability, 1e-12, 1.0);
  const auto uniform = [&](int, double ek) { return pa * M_PI * ek * ek / area; };
  // The empirical alpha is never below the uniform one, so the uniform NFA at each k bounds the
  // data-driven one from below: k is evaluated only where that bound is meaningful (< 1) and
  // below the best so far. A grid over the targets counts those near a prediction.
  constexpr float kCell = 8;
  float x0 = std::numeric_limits<float>::max(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const auto& t : targets) x0 = std::min(x0, t.x), y0 = std::min(y0, t.y), x1 = std::max(x1, t.x), y1 = std::max(y1, t.y);
  const int gw = n ? static_cast<int>((x1 - x0) / kCell) + 1 : 1, gh = n ? static_cast<int>((y1 - y0) / kCell) + 1 : 1;
  std::vector<std::vector<int>> grid(static_cast<std::size_t>(gw) * gh);
  for (std::size_t j = 0; j < n; ++j)
    grid[static_cast<std::size_t>((int)((targets[j].y - y0) / kCell)) * gw + (int)((targets[j].x - x0) / kCell)].push_back((int)j);
  auto count_near = [&](std::size_t self, const cv::Point2f& p, double r) {
    int c = 0;
    // Cell ranges clamped in floating point before the cast (a far prediction stays defined).
    auto cell = [](double v, int n) { return static_cast<int>(std::clamp(std::floor(v / kCell), -1.0, double(n))); };
    const int cx0 = std::max(0, cell(p.x - r - x0, gw)), cx1 = std::min(gw - 1, cell(p.x + r - x0, gw));
    const int cy0 = std::max(0, cell(p.y - r - y0, gh)), cy1 = std::min(gh - 1, cell(p.y + r - y0, gh));
    const double r2 = r * r;
    for (int cy = cy0; cy <= cy1; ++cy)
      for (int cx = cx0; cx <= cx1; ++cx)
        for (int j : grid[static_cast<std::size_t>(cy) * gw + cx])
          if (static_cast<std::size_t>(j) != self) {
            const double dx = targets[j].x - p.x, dy = targets[j].y - p.y;
            c += dx * dx + dy * dy <= r2;
          }
    return c;
  };
  AContrarioResult bound = minimise_nfa(sorted, s, n_out, tests, uniform);
  if (!(bound.log10_nfa < 0)) return bound;  // not meaningful even against a uniform background
  AContrarioResult best;
  best.log10_nfa = 0;
  const int ni = static_cast<int>(n_counted), n_all = static_cast<int>(n);
  for (int k = s + 1; k <= ni; ++k) {
    const double ek = std::max(sorted[k - 1], kMinResidualPx);
    if (!std::isfinite(sorted[k - 1])) break;
    const double lower = nfa_at(ni, k, s, n_out, tests, std::min(1.0, uniform(k, ek)));
    if (!(lower < best.log10_nfa)) continue;
    double empirical = 0;
    for (int r = 0; r < k; ++r)
      empirical += double(count_near(order[r], predicted[order[r]], ek)) / std::max(n_all - 1, 1);
    const double v = nfa_at(ni, k, s, n_out, tests, std::min(1.0, std::max(uniform(k, ek), pa * empirical / k)));
    if (v < best.log10_nfa) {
      best.log10_nfa = v;
      best.k = k;
      best.threshold_px = sorted[k - 1];
      if (v < floor_log10) break;
    }
  }
  return best.k ? best : bound.log10_nfa < 0 ? AContrarioResult{0, bound.k, bound.threshold_px} : bound;
}

}  // namespace skyfix
