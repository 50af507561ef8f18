// Sensor time: every packet carries an int64 count of nanoseconds on its sensor's clock.
//
// Timestamps are opaque to the engine except for their order; by convention sources that
// know absolute time use nanoseconds since the Unix epoch (UTC); simulated data starts at its
// flight's start_utc.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>

namespace skyfix {

using Timestamp = std::int64_t;  // nanoseconds

constexpr Timestamp kTimestampMin = std::numeric_limits<Timestamp>::min();
// "No more packets will ever come": the bound of a closed stream.
constexpr Timestamp kTimestampDone = std::numeric_limits<Timestamp>::max();

constexpr Timestamp seconds_to_ns(double s) { return static_cast<Timestamp>(s * 1e9 + (s >= 0 ? 0.5 : -0.5)); }
constexpr double ns_to_seconds(Timestamp t) { return static_cast<double>(t) * 1e-9; }

// Nanoseconds since the Unix epoch of a UTC calendar time (proleptic Gregorian; no range check).
std::int64_t utc_ns(int year, int month, int day, int hour = 0, int minute = 0, int second = 0);
// An ISO 8601 UTC time, "2026-06-01T10:00:00Z" or with fractions "...:00.250Z" (the Z, or
// +00:00, is required: a local time is refused): nanoseconds since the epoch, or nullopt.
std::optional<Timestamp> parse_iso8601_utc(const std::string& text);
// GPS time: weeks and milliseconds since 1980-01-06T00:00:00Z, `leap_seconds` ahead of UTC (18
// since 2017-01-01). What GNSS receivers, GPS_INPUT and ArduPilot's logs (GWk, GMS) count in.
struct GpsWeekTime {
  int week = 0;
  std::int64_t ms = 0;
};
GpsWeekTime gps_week_time(Timestamp utc_ns, int leap_seconds = 18);
Timestamp utc_from_gps_week(int week, std::int64_t ms, int leap_seconds = 18);

// The system clock now: nanoseconds since the Unix epoch (UTC), the time base of live links and
// of `[executor] clock = "utc"`.
Timestamp utc_now_ns();

}  // namespace skyfix
