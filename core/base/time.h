// Sensor time: every packet carries an int64 count of nanoseconds on its sensor's clock.
//
// Timestamps are opaque to the engine except for their order; by convention sources that
// know absolute time use nanoseconds since the Unix epoch (UTC), and simulated data starts at 0.
#pragma once

#include <cstdint>
#include <limits>

namespace skyfix {

using Timestamp = std::int64_t;  // nanoseconds

constexpr Timestamp kTimestampMin = std::numeric_limits<Timestamp>::min();
// "No more packets will ever come": the bound of a closed stream.
constexpr Timestamp kTimestampDone = std::numeric_limits<Timestamp>::max();

constexpr Timestamp seconds_to_ns(double s) { return static_cast<Timestamp>(s * 1e9 + (s >= 0 ? 0.5 : -0.5)); }
constexpr double ns_to_seconds(Timestamp t) { return static_cast<double>(t) * 1e-9; }

}  // namespace skyfix
