#include "skyfix/sensors/io/mavlink_clock.h"

#include <algorithm>
#include <cmath>

namespace skyfix::mavlink {

void BootClock::add_timesync(std::int64_t tc1_ns, std::int64_t ts1_ns, std::int64_t now_ns) {
  if (ref_ != Reference::kTimesync || tc1_ns <= 0 || now_ns < ts1_ns) return;
  const std::int64_t rtt = now_ns - ts1_ns;
  if (rtt > 1'000'000'000) return;  // an answer to an old request
  rtt_s_ = static_cast<double>(rtt) * 1e-9;
  // The autopilot read its clock about half-way through the round trip.
  add(tc1_ns, ts1_ns + rtt / 2, std::max(rtt_s_ / 2, 1e-4));
}

void BootClock::add_system_time(std::uint64_t unix_us, std::uint32_t boot_ms) {
  if (ref_ != Reference::kSystemTime || unix_us == 0) return;
  // time_boot_ms is whole milliseconds: half a millisecond of uncertainty.
  add(static_cast<std::int64_t>(boot_ms) * 1'000'000, static_cast<std::int64_t>(unix_us) * 1000, 5e-4);
}

void BootClock::add(std::int64_t boot_ns, std::int64_t utc_ns, double sigma_s) {
  if (!s_.empty() && boot_ns + 1'000'000'000 < s_.back().boot_ns) {  // rebooted
    s_.clear();
    ++reboots_;
  }
  s_.push_back({boot_ns, utc_ns - boot_ns, 1.0 / (sigma_s * sigma_s)});
  while (s_.size() > window_) s_.pop_front();
  fit();
}

void BootClock::fit() {
  ref_boot_ = s_.back().boot_ns;
  // Weighted least squares of offset = a + b (boot - ref), in seconds about the newest sample.
  double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  const std::int64_t y0 = s_.back().offset_ns;
  for (const Sample& p : s_) {
    const double x = static_cast<double>(p.boot_ns - ref_boot_) * 1e-9;
    const double y = static_cast<double>(p.offset_ns - y0) * 1e-9;
    sw += p.weight, sx += p.weight * x, sy += p.weight * y, sxx += p.weight * x * x, sxy += p.weight * x * y;
  }
  const double det = sw * sxx - sx * sx;
  const double span = static_cast<double>(s_.back().boot_ns - s_.front().boot_ns) * 1e-9;
  // A drift needs a few samples over a few seconds to be told from noise.
  if (s_.size() >= 4 && span >= 5 && det > 0) {
    rate_ = (sw * sxy - sx * sy) / det;
    rate_ = std::clamp(rate_, -1e-3, 1e-3);  // no crystal drifts 1000 ppm: a bad sample
  } else {
    rate_ = 0;
  }
  const double a = (sy - rate_ * sx) / sw;
  offset_ = y0 + static_cast<std::int64_t>(std::llround(a * 1e9));
}

std::optional<std::int64_t> BootClock::to_utc(std::int64_t boot_ns) const {
  if (s_.empty()) return std::nullopt;
  const double dx = static_cast<double>(boot_ns - ref_boot_);
  return boot_ns + offset_ + static_cast<std::int64_t>(std::llround(rate_ * dx));
}

}  // namespace skyfix::mavlink
