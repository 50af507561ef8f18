// Health: what the realtime executor reports about a running graph (the `health` node type,
// docs/deploy.md). One report per period: per node, its output rate, step times, queued
// packets, losses, and the watchdog's verdict; and the localization status.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "skyfix/core/msg/message.h"
#include "skyfix/core/params/params.h"

namespace skyfix::msg {

constexpr double kHealthRateHz = 1;  // the health node's default report rate

// The health node's settings: the node declares them, the executor reads them (typed).
struct HealthOptions {
  double rate_hz = kHealthRateHz;  // reports per second
  std::string pose_from;           // the node whose pose status is reported (empty: the last that emits poses)
  static void declare(Schema<HealthOptions>& s);
};

struct NodeHealth {
  std::string node;                                 // its name in the config
  double rate_hz = 0;                               // packets it emitted per second since the last report
  double in_hz = 0;                                 // packets it received per second since the last report
  double p50_ms = NAN, p99_ms = NAN, max_ms = NAN;  // its step (process/produce) times since the last report; NaN: none
  std::uint64_t queued = 0;                         // packets waiting at its inputs now
  std::uint64_t drops = 0;                          // packets lost at it so far (full queues, late, malformed)
  std::uint64_t skipped = 0;                        // records it could not use so far (on_bad_input)
  double since_output_s = NAN;                      // seconds since it last emitted; NaN: never yet
  bool stalled = false;  // the watchdog: work waiting and no step finished for [executor] watchdog_s
};

struct Health {
  double wall_s = 0;               // seconds since the run started (wall clock)
  std::string status;              // the last localization status (ok, rejected, lost) of the pose node; "" before any
  std::string pose_node;           // the node it comes from
  std::uint64_t late_batches = 0;  // source batches routed > 50 ms after they were due, so far
  std::vector<NodeHealth> nodes;   // every node of the graph but the health node, in topological order
};

}  // namespace skyfix::msg

namespace skyfix {

// One CSV row per node per report (a long table: filter by `node`), after timestamp_ns.
template <>
struct MessageTraits<msg::Health> {
  static constexpr const char* kName = "Health";
  static constexpr bool kCsvMultiRow = true;
  static constexpr const char* kDoc =
      "the realtime executor's report on a running graph: per node rate, step times, queue, drops, watchdog; "
      "the localization status (one CSV row per node)";
  static void csv_header(std::vector<std::string>& c);
  static void csv_row(const msg::Health& m, std::vector<std::string>& c);
  static void serialize(const msg::Health& m, WireWriter& w);
  static msg::Health deserialize(WireReader& r);
};

}  // namespace skyfix
