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

namespace {

// One replay run: the dirty set of the forward sweep, and the steps of the run in order.
class ReplayRun {
 public:
  explicit ReplayRun(Runtime& rt)
      : rt_(rt), nodes_(rt.nodes()), count_(nodes_.size()), dirty_(count_, 0), first_dirty_(count_),
        monitor_(rt.monitor()), period_(seconds_to_ns(rt.monitor_period_s())) {}

  RunStats run() {
    const auto wall0 = std::chrono::steady_clock::now();
    for (auto& n : nodes_)
      if (n.is_source) advance_source(n);
    propagate();
    const bool stopped = run_sources();
    drain();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    return rt_.finish(wall, stopped);
  }

 private:
  void mark(int i) {
    dirty_[i] = 1;
    first_dirty_ = std::min(first_dirty_, static_cast<std::size_t>(i));
  }
  auto pusher() {
    return [this](int c, int port, const Packet& p) {
      nodes_[c].inputs.push(port, p);
      mark(c);
    };
  }
  void publish_bound(RtNode& n, Timestamp b) { rt_.publish_bound(n, b, [this](int i) { mark(i); }); }

  void close_node(RtNode& n) {
    try {
      rt_.timed(n, 0, [&] { n.node->close(*n.out); }, false);
    } catch (const std::exception& e) {
      rt_.rethrow(n, "close", e);
    }
    rt_.route(n, kTimestampMin, pusher());
    n.closed = true;
    rt_.closed(n);
    publish_bound(n, kTimestampDone);
  }

  // One forward sweep over the dirty nodes: every set that became ready runs and is routed.
  void propagate() {
    const std::size_t start = first_dirty_;
    first_dirty_ = count_;
    for (std::size_t i = start; i < count_; ++i) {
      if (!dirty_[i]) continue;
      dirty_[i] = 0;
      RtNode& n = nodes_[i];
      if (n.closed || n.is_source || n.is_monitor) continue;
      run_ready_sets(n);
      if (!n.closed) publish_bound(n, n.inputs.output_bound());
    }
    first_dirty_ = count_;
  }

  void run_ready_sets(RtNode& n) {
    while (true) {
      Timestamp t = 0;
      std::size_t trigger = 0;
      InputState::Status status;
      try {
        status = n.inputs.next(n.slots, t, trigger);
        if (status == InputState::Status::kReady) {
          rt_.deliver_feedback(n, rt_.take_mail(n), 0);
          n.in->reset(t, trigger);
          rt_.timed(n, 0, [&] { n.node->process(*n.in, *n.out); });
        }
      } catch (const std::exception& e) {
        rt_.rethrow(n, "process", e);
      }
      if (status == InputState::Status::kReady) {
        rt_.route(n, t, pusher());
        continue;
      }
      if (status == InputState::Status::kDone) close_node(n);
      return;
    }
  }

  void advance_source(RtNode& n) {
    rt_.refill(n);
    if (n.next_ts == kTimestampDone) close_node(n);
    else publish_bound(n, n.next_ts);
  }

  // The health node reports once per period of sensor time (replay has no wall-clock pace),
  // after the batch that reaches the report time, and once more at the end.
  void report_if_due() {
    if (!monitor_ || rt_.latest_batch() == kTimestampMin) return;
    if (next_report_ == kTimestampMin) next_report_ = rt_.latest_batch() + period_;
    if (rt_.latest_batch() < next_report_) return;
    while (next_report_ <= rt_.latest_batch()) next_report_ += period_;
    rt_.emit_health(pusher());
    propagate();
  }

  // Source batches in timestamp order until every source has closed or the run is ending;
  // true when a stop request ended it.
  bool run_sources() {
    while (true) {
      if (rt_.ending()) {
        const bool stopped = rt_.stop_requested();
        for (auto& n : nodes_)
          if (n.is_source && !n.closed) {
            n.lookahead.clear();
            close_node(n);
          }
        propagate();
        return stopped;
      }
      RtNode* next = nullptr;
      for (auto& n : nodes_)
        if (n.is_source && !n.closed && (!next || n.next_ts < next->next_ts)) next = &n;
      if (!next) return false;
      next->out->pending().swap(next->lookahead);
      rt_.route(*next, next->next_ts, pusher());
      if (next->has_feedback) {
        // Close the loop within the step: what this batch causes downstream comes back on the
        // back edges before the source produces its next batch (always later than this one).
        publish_bound(*next, next->next_ts + 1);
        propagate();
        rt_.deliver_feedback(*next, rt_.take_mail(*next), 0);
      }
      advance_source(*next);
      propagate();
      report_if_due();
    }
  }

  // Every source has closed, so every bound is final; anything still open drains now.
  void drain() {
    for (auto& n : nodes_) {
      if (!n.closed) {
        mark(n.index);
        propagate();
      }
      if (!n.closed && n.is_monitor) rt_.emit_health(pusher());
      if (!n.closed) close_node(n);
      propagate();
    }
  }

  Runtime& rt_;
  std::vector<RtNode>& nodes_;
  const std::size_t count_;
  std::vector<char> dirty_;
  std::size_t first_dirty_;
  RtNode* monitor_;
  const Timestamp period_;
  Timestamp next_report_ = kTimestampMin;
};

}  // namespace

RunStats run_replay(Runtime& rt) { return ReplayRun(rt).run(); }

}  // namespace skyfix::detail
