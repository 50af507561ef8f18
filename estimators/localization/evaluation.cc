#include "skyfix/estimators/localization/evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

namespace {
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  return i + 1 < v.size() ? v[i] + (pos - i) * (v[i + 1] - v[i]) : v[i];
}
}  // namespace

LocalizationScore score_fixes(const std::vector<msg::PoseEstimate>& fixes,
                              const std::vector<std::pair<double, double>>& truth, double radius_m) {
  if (fixes.size() != truth.size()) throw Error("score_fixes: one truth per fix is needed");
  LocalizationScore s;
  s.frames = static_cast<int>(fixes.size());
  for (std::size_t i = 0; i < fixes.size(); ++i) {
    const auto& f = fixes[i];
    if (f.status == msg::FixStatus::kRejected) ++s.rejected;
    if (f.status == msg::FixStatus::kLost) ++s.lost;
    if (f.status != msg::FixStatus::kOk) continue;
    const double e = std::hypot(f.east_m - truth[i].first, f.north_m - truth[i].second);
    if (e <= radius_m) {
      ++s.localized;
      s.errors_m.push_back(e);
    } else {
      ++s.false_fixes;
    }
  }
  s.median_error_m = quantile(s.errors_m, 0.5);
  s.p90_error_m = quantile(s.errors_m, 0.9);
  s.max_error_m = s.errors_m.empty() ? NAN : *std::max_element(s.errors_m.begin(), s.errors_m.end());
  return s;
}

std::string to_string(const LocalizationScore& s) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "localized %d/%d (%.1f%%), false %d, rejected %d, lost %d, median %.2f m, p90 %.2f m",
                s.localized, s.frames, 100.0 * s.rate(), s.false_fixes, s.rejected, s.lost, s.median_error_m,
                s.p90_error_m);
  return buf;
}

}  // namespace skyfix
