// Scoring map localization against ground truth, as the naip-nd protocol counts it: a frame
// is localized when its status is ok and its centre is within `radius_m` of the truth; a
// false fix is an ok status farther away.
#pragma once

#include <string>
#include <vector>

#include "skyfix/core/msg/estimates.h"

namespace skyfix {

struct LocalizationScore {
  int frames = 0, localized = 0, false_fixes = 0, rejected = 0, lost = 0;
  double median_error_m = NAN, p90_error_m = NAN, max_error_m = NAN;  // over localized frames
  std::vector<double> errors_m;                                       // per localized frame
  double rate() const { return frames ? double(localized) / frames : 0; }
};

// `truth_en`: UTM (E, N) of each frame centre, in the zone of the fixes.
LocalizationScore score_fixes(const std::vector<msg::PoseEstimate>& fixes,
                              const std::vector<std::pair<double, double>>& truth_en, double radius_m = 25);

// "localized 96/100 (96.0%), false 0, median 1.9 m, p90 3.1 m"
std::string to_string(const LocalizationScore& s);

}  // namespace skyfix
