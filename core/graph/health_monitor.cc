// The executor's side of the health node (runtime.h: setup_monitor, make_health): which node's
// pose status is reported, and each report's figures from the running nodes.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "skyfix/core/graph/runtime.h"

namespace skyfix::detail {

namespace {
// Health figures to a thousandth: of a second, a hertz, a millisecond (a microsecond).
double thousandths(double v) { return std::round(v * 1e3) / 1e3; }
}  // namespace

void Runtime::setup_monitor() {
  if (monitor_ < 0) return;
  const auto& spec = nodes_[monitor_].info->spec;
  const msg::HealthOptions o = Schema<msg::HealthOptions>::get().bind(spec.params);
  monitor_period_s_ = 1.0 / o.rate_hz;
  const std::string& pose_from = o.pose_from;
  for (const auto& n : nodes_) {
    if (!pose_from.empty()) {
      if (n.info->spec.name == pose_from) pose_node_ = n.index;
      continue;
    }
    for (const MessageType* t : n.info->output_types)  // the last node emitting poses, in topological order
      if (t == message_type<msg::PoseEstimate>()) pose_node_ = n.index;
  }
  if (!pose_from.empty() && pose_node_ < 0)
    throw Error("health node '" + spec.name + "': pose_from = '" + pose_from + "' names no node of this graph");
  track_steps_ = true;
  last_report_ = std::chrono::steady_clock::now();
}

msg::Health Runtime::make_health(WallTime now) {
  msg::Health h;
  h.wall_s = thousandths(std::chrono::duration<double>(now - t0_).count());
  const double dt = std::max(1e-9, std::chrono::duration<double>(now - last_report_).count());
  last_report_ = now;
  if (pose_node_ >= 0) {
    h.pose_node = nodes_[pose_node_].info->spec.name;
    h.status = nodes_[pose_node_].last_status;
  }
  std::lock_guard<std::mutex> lock(steps_mutex_);
  for (auto& n : nodes_) {
    if (n.is_monitor) continue;
    h.late_batches += n.late_batches;
    msg::NodeHealth r;
    r.node = n.info->spec.name;
    r.rate_hz = thousandths(double(n.packets_out - n.out_at_report) / dt);
    n.out_at_report = n.packets_out;
    if (!n.step_ms.empty()) {
      auto& v = n.step_ms;
      auto at = [&](double q) {
        auto k = v.begin() + static_cast<std::ptrdiff_t>(q * double(v.size() - 1) + 0.5);
        std::nth_element(v.begin(), k, v.end());
        return double(*k);
      };
      r.p50_ms = thousandths(at(0.5));
      r.p99_ms = thousandths(at(0.99));
      r.max_ms = thousandths(double(*std::max_element(v.begin(), v.end())));
      v.clear();
    }
    std::uint64_t in = 0;
    for (std::size_t i = 0; i < n.inputs.size(); ++i) {
      r.queued += n.inputs.queued(i);
      const auto& c = n.inputs.counters(i);
      r.drops += c.dropped_queue_full + c.dropped_sync_incomplete;
      in += c.received;
    }
    r.in_hz = thousandths(double(in - n.in_at_report) / dt);
    n.in_at_report = in;
    // A source's own drops (batches out of order) are counted by its thread outside the
    // realtime executor's lock: they show in --stats, not here.
    if (!n.is_source)
      for (const auto& [_, k] : n.drops) r.drops += k;
    for (const auto& [_, k] : n.bad_input->counts()) r.skipped += k;
    if (n.last_output != WallTime{})
      r.since_output_s = thousandths(std::chrono::duration<double>(now - n.last_output).count());
    r.stalled = n.stalled;
    h.nodes.push_back(std::move(r));
  }
  return h;
}

}  // namespace skyfix::detail
