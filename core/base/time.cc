#include "skyfix/core/base/time.h"

#include <cctype>
#include <chrono>
#include <cstdio>

namespace skyfix {

std::int64_t utc_ns(int year, int month, int day, int hour, int minute, int second) {
  // Days since 1970-01-01 (H. Hinnant's days_from_civil).
  std::int64_t y = year - (month <= 2);
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = static_cast<unsigned>(y - era * 400);
  const unsigned m = static_cast<unsigned>(month), d = static_cast<unsigned>(day);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  const std::int64_t days = era * 146097 + static_cast<std::int64_t>(doe) - 719468;
  return (days * 86400 + hour * 3600 + minute * 60 + second) * 1000000000LL;
}

std::optional<Timestamp> parse_iso8601_utc(const std::string& text) {
  int Y, M, D, h, m, s, used = 0;
  if (std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d%n", &Y, &M, &D, &h, &m, &s, &used) != 6) return std::nullopt;
  if (Y < 1900 || Y > 2200 || M < 1 || M > 12 || D < 1 || D > 31 || h < 0 || h > 23 || m < 0 || m > 59 || s < 0 ||
      s > 60)
    return std::nullopt;  // years outside 1678-2262 do not fit int64 nanoseconds since 1970
  std::int64_t frac = 0;
  std::size_t i = static_cast<std::size_t>(used);
  if (i < text.size() && text[i] == '.') {
    int digits = 0;
    for (++i; i < text.size() && std::isdigit(static_cast<unsigned char>(text[i])); ++i)
      if (digits < 9) {
        frac = frac * 10 + (text[i] - '0');
        ++digits;
      }
    if (digits == 0) return std::nullopt;
    for (; digits < 9; ++digits) frac *= 10;
  }
  const std::string zone = text.substr(i);
  if (zone != "Z" && zone != "+00:00") return std::nullopt;
  return utc_ns(Y, M, D, h, m, s) + frac;
}

Timestamp utc_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

namespace {
constexpr std::int64_t kGpsEpochUnixMs = 315'964'800'000LL;  // 1980-01-06T00:00:00Z
constexpr std::int64_t kWeekMs = 604'800'000LL;
}  // namespace

GpsWeekTime gps_week_time(Timestamp utc_ns, int leap_seconds) {
  const std::int64_t gps_ms = utc_ns / 1'000'000 - kGpsEpochUnixMs + leap_seconds * 1000LL;
  return {static_cast<int>(gps_ms / kWeekMs), gps_ms % kWeekMs};
}

Timestamp utc_from_gps_week(int week, std::int64_t ms, int leap_seconds) {
  return (kGpsEpochUnixMs + week * kWeekMs + ms - leap_seconds * 1000LL) * 1'000'000;
}

}  // namespace skyfix
