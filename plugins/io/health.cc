// health: the realtime executor's report on the running graph, as a stream any sink reads
// (csv_sink for a log, udp_sink for a ground station). The node has no code of its own: the
// executor fills its output (core/graph/runtime.h, emit_health). docs/deploy.md.
#include "skyfix/core/msg/health.h"
#include "skyfix/plugins/io/io_nodes.h"

namespace skyfix::io {
namespace {

class HealthNode final : public Node {
 public:
  using Options = msg::HealthOptions;  // core/msg/health.h: the executor reads them too
  static constexpr const char* kType = "health";
  static void declare(ContractBuilder& c) {
    c.doc("the executor's health report: per node rate, step times, queue, drops, watchdog; localization status")
        .description(
            "Realtime: one report every 1/rate_hz s of wall clock, then one when every source has ended. Per node "
            "(csv_sink: one row each): packets emitted and received per second since the last report, the p50/p99/max "
            "of its "
            "step times since the last report, packets queued at its inputs, packets lost and records skipped so "
            "far, seconds since it last emitted, and `stalled` from the watchdog ([executor] watchdog_s). Replay: "
            "one report per 1/rate_hz s of sensor time. At most one per graph.")
        .monitor()
        .output<msg::Health>("health", "one report per period");
  }
  HealthNode(const Options&, const NodeContext&) {}
};

}  // namespace

NodeType health_type() { return make_node_type<HealthNode>(); }

}  // namespace skyfix::io
