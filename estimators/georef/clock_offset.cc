#include "skyfix/estimators/georef/clock_offset.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/msg/message.h"

namespace skyfix {

ClockOffset estimate_clock_offset(const std::vector<Timestamp>& times, const std::vector<Eigen::Vector3d>& pos,
                                  const TrackInterpolator& track, double search_s) {
  ClockOffset r;
  r.photos = static_cast<int>(std::min(times.size(), pos.size()));
  if (r.photos < 2)
    throw Error("clock offset: " + std::to_string(r.photos) +
                " photos have both a capture time and a position; the offset needs at least 2");
  // Median horizontal distance at an offset, and how many photos it covers.
  auto cost = [&](double off, int* covered) {
    std::vector<double> d;
    for (int i = 0; i < r.photos; ++i)
      if (auto s = track.state(times[i] + seconds_to_ns(off))) d.push_back((s->p_enu - pos[i]).head<2>().norm());
    if (covered) *covered = static_cast<int>(d.size());
    if (2 * static_cast<int>(d.size()) < r.photos) return std::numeric_limits<double>::infinity();
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return d[d.size() / 2];
  };
  const auto [tmin, tmax] = std::minmax_element(times.begin(), times.begin() + r.photos);
  // Offsets that put any photo inside the track, within the search window.
  const double lo = std::max(-search_s, ns_to_seconds(track.start() - *tmax));
  const double hi = std::min(search_s, ns_to_seconds(track.end() - *tmin));
  double best = std::numeric_limits<double>::infinity(), best_off = 0;
  for (double off = std::floor(lo); off <= hi; off += 1.0) {
    const double c = cost(off, nullptr);
    if (c < best) best = c, best_off = off;
  }
  if (!std::isfinite(best))
    throw Error("clock offset: no offset within +-" + format_number(search_s) +
                " s puts half of the photos inside the track: do the photos and the track cover the same flight?");
  // Golden section on [best - 1.5, best + 1.5].
  double a = best_off - 1.5, b = best_off + 1.5;
  const double g = (std::sqrt(5.0) - 1) / 2;
  double c1 = b - g * (b - a), c2 = a + g * (b - a);
  double f1 = cost(c1, nullptr), f2 = cost(c2, nullptr);
  while (b - a > 1e-3) {
    if (f1 < f2) {
      b = c2, c2 = c1, f2 = f1, c1 = b - g * (b - a), f1 = cost(c1, nullptr);
    } else {
      a = c1, c1 = c2, f1 = f2, c2 = a + g * (b - a), f2 = cost(c2, nullptr);
    }
  }
  double off = (a + b) / 2;
  double c = cost(off, &r.covered);
  if (!(c <= best)) off = best_off, c = cost(off, &r.covered);
  r.offset_s = off;
  r.median_distance_m = c;
  return r;
}

}  // namespace skyfix
