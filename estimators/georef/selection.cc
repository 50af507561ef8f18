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

}  // namespace skyfix
