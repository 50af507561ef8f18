// Choosing the photos a photogrammetry job should use, and saying why each other one was left
// out: blur, flying height and overlap.
//
//   std::vector<SelectionItem> items = ...;   // in capture order
//   select_by_blur(items, 0.35);
//   select_by_height(items, 0.15, 2.0);
//   select_by_overlap(items, footprints, 0.8);
//   for (auto& i : items) if (!i.dropped.empty()) std::cout << i.name << ": " << i.dropped;
//
// An item already dropped (no time, no position) is left as it is by every step.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "skyfix/estimators/georef/footprint.h"

namespace skyfix {

struct SelectionItem {
  std::string name;
  double blur = std::numeric_limits<double>::quiet_NaN();
  double height_m = std::numeric_limits<double>::quiet_NaN();  // above the ground
  double vertical_speed_mps = std::numeric_limits<double>::quiet_NaN();
  std::string dropped;  // empty: kept
};

// Drops items whose Crete blur is above `max_blur`.
void select_by_blur(std::vector<SelectionItem>& items, double max_blur);
// Drops items taken in ascent or descent: a height more than `tolerance` (a fraction) away
// from the cruise height (the median of the items' heights), or a vertical speed above
// `max_vertical_speed_mps`.
void select_by_height(std::vector<SelectionItem>& items, double tolerance, double max_vertical_speed_mps);
// Thins a sequence to `target` overlap: walking in order, an item is dropped when the next
// kept candidate still overlaps the last kept item by at least `target` (so the kept
// sequence overlaps by at least `target` wherever the photos allow). Items without a valid
// footprint are kept (nothing is known against them). The reason gives the overlap and the
// ground distance to the last kept item.
void select_by_overlap(std::vector<SelectionItem>& items, const std::vector<Footprint>& footprints, double target);

}  // namespace skyfix
