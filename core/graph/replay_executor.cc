// The replay executor: one thread, global timestamp order, deterministic.
//
// Nodes live in topological order, so everything a node emits goes to later positions. After
// each source batch one forward sweep over the dirty nodes runs every set that became ready,
// routes its outputs and publishes the node's new bound. The next batch comes from the source
// with the earliest pending timestamp (ties: the earlier source in topological order).
// A source that a back edge feeds has its batch propagated before it produces the next one,
// so the loop closes within one step and replay stays deterministic.
#include <algorithm>
#include <chrono>

#include "skyfix/core/graph/runtime.h"

namespace skyfix::detail {

RunStats run_replay(Runtime& rt) {
  auto& nodes = rt.nodes();
  const std::size_t count = nodes.size();
  const auto wall0 = std::chrono::steady_clock::now();
  std::vector<char> dirty(count, 0);
  std::size_t first_dirty = count;

  auto mark = [&](int i) {
    dirty[i] = 1;
    first_dirty = std::min(first_dirty, static_cast<std::size_t>(i));
  };
  auto push = [&](int c, int port, const Packet& p) {
    nodes[c].inputs.push(port, p);
    mark(c);
  };
  auto publish_bound = [&](RtNode& n, Timestamp b) { rt.publish_bound(n, b, mark); };
  auto close_node = [&](RtNode& n) {
    try {
      rt.timed(n, 0, [&] { n.node->close(*n.out); }, false);
    } catch (const std::exception& e) {
      rt.rethrow(n, "close", e);
    }
    rt.route(n, kTimestampMin, push);
    n.closed = true;
    rt.closed(n);
    publish_bound(n, kTimestampDone);
  };
  auto propagate = [&] {
    const std::size_t start = first_dirty;
    first_dirty = count;
    for (std::size_t i = start; i < count; ++i) {
      if (!dirty[i]) continue;
      dirty[i] = 0;
      RtNode& n = nodes[i];
      if (n.closed || n.is_source || n.is_monitor) continue;
      while (true) {
        Timestamp t = 0;
        std::size_t trigger = 0;
        InputState::Status status;
        try {
          status = n.inputs.next(n.slots, t, trigger);
          if (status == InputState::Status::kReady) {
            rt.deliver_feedback(n, rt.take_mail(n), 0);
            n.in->reset(t, trigger);
            rt.timed(n, 0, [&] { n.node->process(*n.in, *n.out); });
          }
        } catch (const std::exception& e) {
          rt.rethrow(n, "process", e);
        }
        if (status == InputState::Status::kReady) {
          rt.route(n, t, push);
          continue;
        }
        if (status == InputState::Status::kDone) close_node(n);
        break;
      }
      if (!n.closed) publish_bound(n, n.inputs.output_bound());
    }
    first_dirty = count;
  };
  auto advance_source = [&](RtNode& n) {
    rt.refill(n);
    if (n.next_ts == kTimestampDone) close_node(n);
    else publish_bound(n, n.next_ts);
  };

  for (auto& n : nodes)
    if (n.is_source) advance_source(n);
  propagate();

  // The health node reports once per period of sensor time (replay has no wall-clock pace),
  // after the batch that reaches the report time, and once more at the end.
  RtNode* monitor = rt.monitor();
  const Timestamp period = seconds_to_ns(rt.monitor_period_s());
  Timestamp next_report = kTimestampMin;
  auto report_if_due = [&] {
    if (!monitor || rt.latest_batch() == kTimestampMin) return;
    if (next_report == kTimestampMin) next_report = rt.latest_batch() + period;
    if (rt.latest_batch() < next_report) return;
    while (next_report <= rt.latest_batch()) next_report += period;
    rt.emit_health(push);
    propagate();
  };

  bool stopped = false;
  while (true) {
    if (rt.ending()) {
      stopped = rt.stop_requested();
      for (auto& n : nodes)
        if (n.is_source && !n.closed) {
          n.lookahead.clear();
          close_node(n);
        }
      propagate();
      break;
    }
    RtNode* next = nullptr;
    for (auto& n : nodes)
      if (n.is_source && !n.closed && (!next || n.next_ts < next->next_ts)) next = &n;
    if (!next) break;
    next->out->pending().swap(next->lookahead);
    rt.route(*next, next->next_ts, push);
    if (next->has_feedback) {
      // Close the loop within the step: what this batch causes downstream comes back on the
      // back edges before the source produces its next batch (always later than this one).
      publish_bound(*next, next->next_ts + 1);
      propagate();
      rt.deliver_feedback(*next, rt.take_mail(*next), 0);
    }
    advance_source(*next);
    propagate();
    report_if_due();
  }
  // Every source has closed, so every bound is final; anything still open drains now.
  for (auto& n : nodes) {
    if (!n.closed) {
      mark(n.index);
      propagate();
    }
    if (!n.closed && n.is_monitor) rt.emit_health(push);
    if (!n.closed) close_node(n);
    propagate();
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return rt.finish(wall, stopped);
}

}  // namespace skyfix::detail
