#include "skyfix/estimators/georef/selection.h"

#include <algorithm>
#include <cmath>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/msg/message.h"

namespace skyfix {
namespace {

std::string pct(double f) { return std::to_string(static_cast<int>(std::lround(f * 100))) + "%"; }
std::string num(double v, int decimals) {
  const double k = std::pow(10.0, decimals);
  return format_number(std::round(v * k) / k);
}

}  // namespace

void select_by_blur(std::vector<SelectionItem>& items, double max_blur) {
  for (auto& i : items)
    if (i.dropped.empty() && std::isfinite(i.blur) && i.blur > max_blur)
      i.dropped = "blurred: " + num(i.blur, 3) + " > " + num(max_blur, 3);
}

void select_by_height(std::vector<SelectionItem>& items, double tolerance, double max_vs) {
  std::vector<double> h;
  for (const auto& i : items)
    if (i.dropped.empty() && std::isfinite(i.height_m)) h.push_back(i.height_m);
  if (h.empty()) return;
  std::nth_element(h.begin(), h.begin() + h.size() / 2, h.end());
  const double cruise = h[h.size() / 2];
  for (auto& i : items) {
    if (!i.dropped.empty()) continue;
    if (std::isfinite(i.height_m) && std::fabs(i.height_m - cruise) > tolerance * cruise)
      i.dropped = std::string(i.height_m < cruise ? "ascent or descent" : "above the cruise height") + ": " +
                  num(i.height_m, 1) + " m above the ground, cruise " + num(cruise, 1) + " m (tolerance " +
                  pct(tolerance) + ")";
    else if (std::isfinite(i.vertical_speed_mps) && std::fabs(i.vertical_speed_mps) > max_vs)
      i.dropped = std::string(i.vertical_speed_mps > 0 ? "climbing" : "descending") + " at " +
                  num(std::fabs(i.vertical_speed_mps), 2) + " m/s (max_vertical_speed_mps " + num(max_vs, 2) + ")";
  }
}

void select_by_overlap(std::vector<SelectionItem>& items, const std::vector<Footprint>& fp, double target) {
  std::vector<std::size_t> cand;
  for (std::size_t i = 0; i < items.size(); ++i)
    if (items[i].dropped.empty()) cand.push_back(i);
  if (cand.size() < 3) return;
  std::size_t last = cand[0];
  for (std::size_t k = 1; k + 1 < cand.size(); ++k) {
    const std::size_t i = cand[k], next = cand[k + 1];
    if (!fp[last].valid || !fp[i].valid || !fp[next].valid) {
      last = i;
      continue;
    }
    const double o_next = overlap_fraction(fp[last], fp[next]);
    if (o_next >= target - 1e-6) {  // footprints intersect in single precision
      items[i].dropped = "overlap: " + items[last].name + " and " + items[next].name + " still overlap by " +
                         pct(o_next) + " without it (target " + pct(target) + "); " +
                         num((fp[i].centre - fp[last].centre).head<2>().norm(), 1) + " m from " + items[last].name;
    } else {
      last = i;
    }
  }
}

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
