// Internal to the executors: a graph's nodes instantiated, their queues, and the rules for
// delivering what they emit. Not part of the public API.
#pragma once

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "skyfix/core/base/log.h"
#include "skyfix/core/graph/executor.h"
#include "skyfix/core/graph/input_state.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/health.h"

namespace skyfix::detail {

class LatencyRecorder {
 public:
  void add(std::int64_t ns);
  void fill(NodeRunStats& s) const;

 private:
  std::vector<std::int64_t> samples_;  // reservoir of at most kMax samples
  std::uint64_t seen_ = 0, rng_ = 0x9E3779B97F4A7C15ull;
  std::int64_t max_ = 0, total_ = 0;
  static constexpr std::size_t kMax = 1 << 20;
};

struct TraceEvent {
  int node;
  int thread;
  std::int64_t start_ns, dur_ns;
};

struct RtNode;
// Writes `events` of `nodes` as a Chrome trace (trace.cc); throws Error when `path` cannot be written.
void write_chrome_trace(const std::string& path, const std::vector<RtNode>& nodes, const std::vector<TraceEvent>& events);

struct RtNode {
  const Graph::Node* info = nullptr;
  int index = 0;  // position in topological order
  std::unique_ptr<Node> node;
  InputState inputs;
  std::vector<Packet> slots;
  std::unique_ptr<InputSet> in;
  std::unique_ptr<Outputs> out;
  std::vector<Timestamp> last_out;          // per output port
  std::vector<std::vector<std::pair<int, int>>> consumers;  // per output: (runtime index, port)
  std::vector<std::vector<std::pair<int, int>>> feedback_to;  // per output: back edges (runtime index, port)
  // Packets that arrived on back edges, for Node::feedback() before the node's next step.
  std::vector<std::pair<std::size_t, Packet>> mailbox;
  bool has_feedback = false;  // a back edge ends at one of its inputs
  Timestamp out_bound = kTimestampMin;
  bool is_source = false, closed = false;
  // Sources: the next batch, produced ahead so that its timestamp is known.
  std::vector<std::pair<std::size_t, Packet>> lookahead;
  Timestamp next_ts = kTimestampMin, last_batch_ts = kTimestampMin;
  bool source_ended = false;
  // Stats.
  std::uint64_t calls = 0, packets_out = 0;
  std::map<std::string, std::uint64_t> drops;
  std::shared_ptr<BadInputLog> bad_input;    // what the node reported it could not use
  std::vector<char> silent;                  // sources, per output: warned of a silence not yet over
  std::map<std::string, std::uint64_t> silences;  // output port -> silences longer than the timeout
  std::uint64_t late_batches = 0;            // realtime sources: routed > RunStats::kLateMs after due
  double max_late_ms = 0;
  LatencyRecorder latency;
  // Health and the watchdog (runtime.cc, health_report/watch_stalls). Under the realtime
  // executor's lock unless noted.
  bool is_monitor = false;                   // the health node: the executor emits its reports
  bool is_recorder = false;                  // handed other nodes' packets; closed by finish()
  std::vector<std::vector<std::pair<int, int>>> recorded_by;  // per output: (recorder's runtime index, channel)
  using WallTime = std::chrono::steady_clock::time_point;
  std::vector<float> step_ms;                // step times since the last report (steps_mutex_)
  WallTime last_step_end{};                  // when its last step finished (steps_mutex_)
  WallTime last_output{};                    // when it last emitted
  WallTime waiting_since{};                  // put on the ready list / began its batch / began producing
  bool producing = false;                    // sources: in produce() for the next batch
  std::uint64_t out_at_report = 0, in_at_report = 0;  // packets out and in at the last report
  std::string last_status;                   // PoseEstimate outputs: the last status emitted
  bool stalled = false;
  std::uint64_t stalls = 0;
};

using WallTime = RtNode::WallTime;

class Runtime {
 public:
  Runtime(const Graph& graph, const RunOptions& options);

  std::vector<RtNode>& nodes() { return nodes_; }
  const RunOptions& options() const { return options_; }
  bool stop_requested() const { return options_.stop && options_.stop->load(std::memory_order_relaxed); }
  // Sources should end: a stop request, or the [executor] end_with source has ended.
  bool ending() const { return stop_requested() || ended_.load(std::memory_order_relaxed); }
  // Called when node n has closed: ends the run when n is the end_with source.
  void closed(const RtNode& n);

  // Checks and routes what `n` emitted while handling timestamp `t` (kTimestampMin: close()).
  // `push` is called as push(consumer, port, packet) for every delivery.
  template <class Push>
  void route(RtNode& n, Timestamp t, Push&& push);

  // Counts a dropped packet; the first drop of each reason per node is logged as a warning.
  // `detail` is logged with the first one only.
  void drop(RtNode& n, const std::string& reason, std::uint64_t count = 1, const std::string& detail = "");

  // Sources: a batch of `n` at sensor time t is being routed. Warns (once per silence) of every
  // other source output that has emitted before, is not closed, and has been silent for longer
  // than [executor] silence_timeout_s; notes when n's own silent outputs speak again.
  void watch_silence(RtNode& n, Timestamp t);

  // Raises n's output bound to b and tells its consumers; mark(c) for each consumer whose
  // input bound moved.
  template <class Mark>
  void publish_bound(RtNode& n, Timestamp b, Mark&& mark);

  // Hands `mail` (what take_mail(n) took) to Node::feedback() in arrival order. The realtime
  // executor takes the mailbox under its lock and delivers outside it.
  using Mail = std::vector<std::pair<std::size_t, Packet>>;
  static Mail take_mail(RtNode& n) { return std::exchange(n.mailbox, {}); }
  void deliver_feedback(RtNode& n, const Mail& mail, int thread);

  // Calls produce() until it emits or ends; fills n.lookahead and n.next_ts.
  void refill(RtNode& n);

  // Times a node call into stats and trace. `counted`: a produce()/process() call (close() is not).
  template <class F>
  void timed(RtNode& n, int thread, F&& f, bool counted = true);

  // Opens every node, then asks each recorder which ports it records.
  void open_all();
  // Closes the recorders (after every other node has closed) and collects the stats.
  RunStats finish(double wall_s, bool stopped);
  // The health node (at most one per graph), or nullptr; its report period in seconds.
  RtNode* monitor() { return monitor_ < 0 ? nullptr : &nodes_[monitor_]; }
  double monitor_period_s() const { return monitor_period_s_; }
  // The newest source batch routed so far (the run's "now" in sensor time).
  Timestamp latest_batch() const { return latest_batch_; }
  // Emits a report on the health node's output at a timestamp after its last one and at least
  // latest_batch(): rates since the previous report, step-time percentiles, queues, drops, the
  // watchdog's flags, the pose node's status. Routes it with `push`. The realtime executor holds its lock.
  template <class Push>
  void emit_health(Push&& push);
  // Realtime: flags every node whose wait (ready, mid-step, or a source producing) has lasted
  // longer than [executor] watchdog_s, and clears the flag of nodes that moved on. Logs each
  // stall once, and its end. `busy(i)`: node i is mid-batch. Called with the executor's lock held.
  template <class Busy>
  void watch_stalls(WallTime now, Busy&& busy);
  [[noreturn]] void rethrow(const RtNode& n, const char* phase, const std::exception& e) const;

 private:
  const Graph& graph_;
  RunOptions options_;
  std::vector<RtNode> nodes_;
  std::vector<TraceEvent> trace_;
  int end_with_ = -1;  // runtime index of the [executor] end_with source
  std::atomic<bool> ended_{false};
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
  std::mutex trace_mutex_;
  Timestamp silence_timeout_ = 0;  // ns; 0: off
  // Health: step times are recorded outside the executor's lock, under this one.
  int monitor_ = -1;  // runtime index of the health node
  double monitor_period_s_ = 1;
  int pose_node_ = -1;  // whose PoseEstimate status the report carries
  bool track_steps_ = false;
  std::mutex steps_mutex_;
  Timestamp latest_batch_ = kTimestampMin;
  WallTime last_report_{};
  msg::Health make_health(WallTime now);
  void setup_monitor();  // the health node's parameters; throws Error for a bad pose_from
};

template <class Push>
void Runtime::route(RtNode& n, Timestamp t, Push&& push) {
  auto& pending = n.out->pending();
  const auto& outputs = n.info->contract().outputs;
  if (n.is_source && t != kTimestampMin && silence_timeout_ > 0) watch_silence(n, t);
  if (n.is_source && t != kTimestampMin && t > latest_batch_) latest_batch_ = t;
  if (monitor_ >= 0 && !pending.empty()) n.last_output = std::chrono::steady_clock::now();
  for (auto& [port, p] : pending) {
    if (port >= outputs.size() || p.empty()) {
      drop(n, "empty packet or bad port");
      continue;
    }
    if (t != kTimestampMin && p.timestamp() < t) {
      drop(n, "emitted before the input's timestamp on '" + outputs[port].name + "'");
      continue;
    }
    if (p.timestamp() <= n.last_out[port]) {
      drop(n, "non-increasing timestamp on '" + outputs[port].name + "'");
      continue;
    }
    const MessageType* want = n.info->output_types[port];
    if (want && p.type() != want)
      throw Error("node '" + n.info->spec.name + "' emitted " + p.type_name() + " on output '" + outputs[port].name +
                  "', which carries " + want->name);
    if (n.is_source && t != kTimestampMin && port < n.silent.size() && n.silent[port]) {
      n.silent[port] = 0;
      SKYFIX_LOG_INFO("source '{}' output '{}' emits again after {:.1f} s", n.info->spec.name, outputs[port].name,
                      ns_to_seconds(p.timestamp() - n.last_out[port]));
    }
    n.last_out[port] = p.timestamp();
    ++n.packets_out;
    if (monitor_ >= 0 && p.type() == message_type<msg::PoseEstimate>())
      n.last_status = msg::to_string(p.template get<msg::PoseEstimate>().status);
    for (const auto& [c, cport] : n.consumers[port]) {
      const MessageType* in_type = nodes_[c].info->contract().inputs[cport].type;
      if (in_type && p.type() != in_type)
        throw Error("node '" + nodes_[c].info->spec.name + "' input '" +
                    nodes_[c].info->contract().inputs[cport].name + "' expects " + in_type->name + ", got " +
                    p.type_name() + " from node '" + n.info->spec.name + "'");
      push(c, cport, p);
    }
    for (const auto& [r, channel] : n.recorded_by[port]) {
      ++nodes_[r].calls;
      try {
        nodes_[r].node->record(channel, p);
      } catch (const std::exception& e) {
        rethrow(nodes_[r], "record", e);
      }
    }
    for (const auto& [c, cport] : n.feedback_to[port]) {
      const MessageType* in_type = nodes_[c].info->contract().inputs[cport].type;
      if (in_type && p.type() != in_type)
        throw Error("node '" + nodes_[c].info->spec.name + "' feedback input '" +
                    nodes_[c].info->contract().inputs[cport].name + "' expects " + in_type->name + ", got " +
                    p.type_name() + " from node '" + n.info->spec.name + "'");
      if (!nodes_[c].closed) nodes_[c].mailbox.emplace_back(cport, p);
    }
  }
  pending.clear();
}

template <class Mark>
void Runtime::publish_bound(RtNode& n, Timestamp b, Mark&& mark) {
  if (b <= n.out_bound) return;
  n.out_bound = b;
  for (const auto& outs : n.consumers)
    for (const auto& [c, port] : outs)
      if (nodes_[c].inputs.raise_bound(port, b)) mark(c);
}

template <class F>
void Runtime::timed(RtNode& n, int thread, F&& f, bool counted) {
  if (counted) ++n.calls;
  if (!options_.measure_latency && options_.trace_path.empty() && !track_steps_) {
    f();
    return;
  }
  const auto a = std::chrono::steady_clock::now();
  f();
  const auto b = std::chrono::steady_clock::now();
  const std::int64_t dur = std::chrono::duration_cast<std::chrono::nanoseconds>(b - a).count();
  if (track_steps_) {
    std::lock_guard<std::mutex> lock(steps_mutex_);
    if (n.step_ms.size() < 100000) n.step_ms.push_back(static_cast<float>(double(dur) * 1e-6));
    n.last_step_end = b;
  }
  if (!options_.measure_latency && options_.trace_path.empty()) return;
  n.latency.add(dur);
  if (!options_.trace_path.empty()) {
    std::lock_guard<std::mutex> lock(trace_mutex_);
    trace_.push_back({n.index, thread, std::chrono::duration_cast<std::chrono::nanoseconds>(a - t0_).count(), dur});
  }
}

template <class Push>
void Runtime::emit_health(Push&& push) {
  RtNode& m = nodes_[monitor_];
  if (m.closed) return;
  const auto now = std::chrono::steady_clock::now();
  Timestamp t = std::max(latest_batch_, m.last_out[0] == kTimestampMin ? latest_batch_ : m.last_out[0] + 1);
  if (t == kTimestampMin) t = 0;
  m.out->emit(0, Packet::make(t, make_health(now)));
  route(m, t, push);
}

template <class Busy>
void Runtime::watch_stalls(WallTime now, Busy&& busy) {
  const double limit = graph_.executor().watchdog_s;
  if (limit <= 0) return;
  std::lock_guard<std::mutex> lock(steps_mutex_);
  for (auto& n : nodes_) {
    if (n.closed || n.is_monitor) continue;
    const bool mid_step = !n.is_source && busy(n.index);
    const bool waiting = n.is_source ? n.producing : (mid_step || n.waiting_since != WallTime{});
    if (!waiting) {
      if (n.stalled) SKYFIX_LOG_INFO("watchdog: node '{}' moves again", n.info->spec.name);
      n.stalled = false;
      continue;
    }
    // Mid-batch, the clock restarts at each finished step.
    const WallTime since = mid_step ? std::max(n.waiting_since, n.last_step_end) : n.waiting_since;
    const double s = std::chrono::duration<double>(now - since).count();
    if (s > limit && !n.stalled) {
      n.stalled = true;
      ++n.stalls;
      SKYFIX_LOG_WARN("watchdog: node '{}' ({}) {} for {:.1f} s ([executor] watchdog_s = {}); the run goes on",
                      n.info->spec.name, n.info->spec.type,
                      n.is_source ? "has been producing its next batch"
                      : mid_step  ? "has been inside one step"
                                  : "has been ready with no worker free to run it",
                      s, format_number(limit));
    } else if (s <= limit && n.stalled) {
      SKYFIX_LOG_INFO("watchdog: node '{}' moves again", n.info->spec.name);
      n.stalled = false;
    }
  }
}

RunStats run_replay(Runtime& rt);
RunStats run_realtime(Runtime& rt, const ExecutorOptions& options);

}  // namespace skyfix::detail
