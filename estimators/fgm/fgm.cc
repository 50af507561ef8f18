#include "skyfix/estimators/fgm/fgm.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace skyfix {

void FgmOptions::declare(Schema<FgmOptions>& s) {
  s.param("group_size", &FgmOptions::group_size).range(3, 256).doc("K: matches in a feature's group (nearest in the query)");
  s.param("rings", &FgmOptions::rings).range(1, 16).doc("M: rings cut by the circles rho = d/r = 1/i");
  s.param("sectors", &FgmOptions::sectors).range(1, 64).doc("L: radial half-lines, measured from the reference");
  s.param("references", &FgmOptions::references).range(1, 64).doc("R: nearest group members tried as the reference P");
  s.param("min_agreeing", &FgmOptions::min_agreeing)
      .range(1, 256)
      .doc("members whose cells must agree for a match to be kept (in the last pass; earlier passes need less)");
  s.param("passes", &FgmOptions::passes)
      .range(1, 10)
      .doc("passes with tightening thresholds, each drawing groups from the matches the previous one kept");
}

namespace {

int cell(const cv::Point2f& center, const cv::Point2f& ref, const cv::Point2f& p, int rings, int sectors) {
  const cv::Point2f dr = ref - center, dp = p - center;
  const double d = std::hypot(dr.x, dr.y), r = std::hypot(dp.x, dp.y);
  if (d < 1e-6 || r < 1e-6) return -1;
  const int ring = r < d ? 0 : std::min(rings - 1, static_cast<int>(std::floor(r / d)));  // circles r = i d
  double a = std::atan2(dp.y, dp.x) - std::atan2(dr.y, dr.x);
  a = std::fmod(a + 4 * M_PI, 2 * M_PI);
  const int sector = std::min(sectors - 1, static_cast<int>(a / (2 * M_PI / sectors)));
  return ring * sectors + sector;
}

std::vector<unsigned char> one_pass(const std::vector<cv::Point2f>& q, const std::vector<cv::Point2f>& t,
                                    const std::vector<int>& pool, const FgmOptions& o) {
  const std::size_t n = q.size();
  std::vector<unsigned char> keep(n, 0);
  std::vector<std::pair<float, int>> dist;
  dist.reserve(pool.size());
  for (std::size_t k = 0; k < n; ++k) {
    dist.clear();
    for (int j : pool) {
      if (static_cast<std::size_t>(j) == k) continue;
      const cv::Point2f d = q[j] - q[k];
      const float r2 = d.x * d.x + d.y * d.y;
      if (r2 > 1e-6f) dist.emplace_back(r2, j);
    }
    const std::size_t K = std::min<std::size_t>(o.group_size, dist.size());
    if (K < 2) continue;
    std::partial_sort(dist.begin(), dist.begin() + static_cast<std::ptrdiff_t>(K), dist.end());
    int best = 0;
    for (std::size_t ri = 0; ri < std::min<std::size_t>(o.references, K); ++ri) {
      const int p = dist[ri].second;
      int agree = 0;
      for (std::size_t m = 0; m < K; ++m) {
        const int j = dist[m].second;
        if (j == p) continue;
        const int cq = cell(q[k], q[p], q[j], o.rings, o.sectors);
        if (cq >= 0 && cq == cell(t[k], t[p], t[j], o.rings, o.sectors)) ++agree;
      }
      best = std::max(best, agree);
    }
    keep[k] = best >= o.min_agreeing ? 1 : 0;
  }
  return keep;
}

}  // namespace

std::vector<unsigned char> fgm_filter(const std::vector<cv::Point2f>& q, const std::vector<cv::Point2f>& t,
                                      const FgmOptions& o) {
  std::vector<int> pool(q.size());
  std::iota(pool.begin(), pool.end(), 0);
  std::vector<unsigned char> keep(q.size(), 0);
  for (int pass = 0; pass < o.passes; ++pass) {
    // Thresholds tighten: a loose first pass cleans the pool (at 90% outliers a group holds
    // only two or three inliers), later passes judge every match against that cleaner pool.
    FgmOptions po = o;
    po.min_agreeing = std::max(2, o.min_agreeing * (pass + 1) / o.passes);
    keep = one_pass(q, t, pool, po);
    std::vector<int> next;
    for (std::size_t i = 0; i < keep.size(); ++i)
      if (keep[i]) next.push_back(static_cast<int>(i));
    if (next.size() < 3) break;
    pool = std::move(next);
  }
  return keep;
}

}  // namespace skyfix
