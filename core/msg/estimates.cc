#include "skyfix/core/msg/estimates.h"

#include <cmath>

namespace skyfix {

const char* msg::to_string(FixStatus s) {
  switch (s) {
    case FixStatus::kOk: return "ok";
    case FixStatus::kRejected: return "rejected";
    case FixStatus::kLost: return "lost";
  }
  return "unknown";
}

void MessageTraits<msg::PoseEstimate>::csv_row(const msg::PoseEstimate& m, std::vector<std::string>& c) {
  c.push_back(m.image);
  c.push_back(msg::to_string(m.status));
  const bool ok = m.status == msg::FixStatus::kOk;
  const double nan = std::nan("");
  push_cells(c, {ok ? m.lat_deg : nan, ok ? m.lon_deg : nan, ok ? m.alt_m : nan, ok ? m.east_m : nan,
                 ok ? m.north_m : nan, double(m.utm_zone), ok ? m.heading_deg : nan, double(m.inliers),
                 std::sqrt(m.covariance_enu(0, 0)), std::sqrt(m.covariance_enu(1, 1))});
  c.push_back(m.source);
  c.push_back(m.reason);
}

}  // namespace skyfix
