#include "skyfix/core/graph/runtime.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <fstream>
#include <thread>

#include "skyfix/core/base/log.h"

namespace skyfix {
namespace detail {

void LatencyRecorder::add(std::int64_t ns) {
  ++seen_;
  total_ += ns;
  max_ = std::max(max_, ns);
  if (samples_.size() < kMax) {
    samples_.push_back(ns);
    return;
  }
  // Reservoir sampling with a fixed-seed xorshift: runs stay reproducible.
  rng_ ^= rng_ << 13;
  rng_ ^= rng_ >> 7;
  rng_ ^= rng_ << 17;
  const std::uint64_t j = rng_ % seen_;
  if (j < kMax) samples_[j] = ns;
}

void LatencyRecorder::fill(NodeRunStats& s) const {
  if (samples_.empty()) return;
  std::vector<std::int64_t> v = samples_;
  auto pct = [&](double q) {
    const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * double(v.size() - 1) + 0.5));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return double(v[k]) * 1e-3;
  };
  s.p50_us = pct(0.5);
  s.p90_us = pct(0.9);
  s.p99_us = pct(0.99);
  s.max_us = double(max_) * 1e-3;
  s.total_ms = double(total_) * 1e-6;
}

Runtime::Runtime(const Graph& graph, const RunOptions& options)
    : graph_(graph), options_(options), silence_timeout_(seconds_to_ns(graph.executor().silence_timeout_s)) {
  const auto& order = graph.topological_order();
  std::vector<int> position(graph.nodes().size());
  for (std::size_t k = 0; k < order.size(); ++k) position[order[k]] = static_cast<int>(k);
  nodes_.resize(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const auto& g = graph.nodes()[order[k]];
    auto& n = nodes_[k];
    n.info = &g;
    n.index = static_cast<int>(k);
    const auto& c = g.contract();
    n.is_source = c.is_source();
    std::vector<bool> connected;  // for the input queues: back edges have none
    for (const auto& e : g.input_from) {
      connected.push_back(e.node >= 0 && !e.back);
      n.has_feedback |= e.node >= 0 && e.back;
    }
    n.inputs = InputState(c, connected, seconds_to_ns(g.spec.sync_tolerance_s));
    n.in = std::make_unique<InputSet>(&c, &n.slots);
    n.out = std::make_unique<Outputs>(&c);
    n.last_out.assign(c.outputs.size(), kTimestampMin);
    n.consumers.resize(c.outputs.size());
    n.feedback_to.resize(c.outputs.size());
    n.recorded_by.resize(c.outputs.size());
    for (std::size_t o = 0; o < c.outputs.size(); ++o)
      for (const auto& e : g.consumers[o]) (e.back ? n.feedback_to : n.consumers)[o].push_back({position[e.node], e.port});
    NodeContext ctx;
    ctx.name = g.spec.name;
    ctx.config_dir = g.spec.base_dir;
    ctx.stop = options.stop;
    ctx.registry = &graph.registry();
    n.bad_input = std::make_shared<BadInputLog>(
        g.spec.name, parse_bad_input_policy(g.spec.on_bad_input.empty() ? graph.executor().on_bad_input
                                                                         : g.spec.on_bad_input));
    ctx.bad_input = n.bad_input;
    n.silent.assign(c.outputs.size(), 0);
    for (std::size_t p = 0; p < g.input_from.size(); ++p)
      if (g.input_from[p].node >= 0) {
        const auto& up = graph.nodes()[g.input_from[p].node].spec;
        ctx.upstream.push_back({c.inputs[p].name, up.name, up.type, &up.params});
      }
    if (!graph.executor().end_with.empty() && g.spec.name == graph.executor().end_with) end_with_ = n.index;
    if (c.monitor) {
      if (monitor_ >= 0)
        throw Error("node '" + g.spec.name + "' is a second health node (the first is '" +
                    nodes_[monitor_].info->spec.name + "'): a graph has at most one; give it several sinks instead");
      monitor_ = n.index;
      n.is_monitor = true;
      n.is_source = false;
    }
    if (c.recorder) {
      // Outside the executors' bookkeeping from the start: never scheduled, closed by finish().
      n.is_recorder = true;
      n.closed = true;
    }
    try {
      n.node = g.entry->type.create(g.spec.params, ctx);
    } catch (const std::exception& e) {
      rethrow(n, "configure", e);
    }
  }
  setup_monitor();
}

void Runtime::closed(const RtNode& n) {
  if (n.index != end_with_ || ended_) return;
  SKYFIX_LOG_INFO("'{}' has ended ([executor] end_with): ending the other sources", n.info->spec.name);
  ended_ = true;
}

void Runtime::rethrow(const RtNode& n, const char* phase, const std::exception& e) const {
  throw Error("node '" + n.info->spec.name + "' (" + n.info->spec.type + ") failed in " + phase + ": " + e.what() +
              " [declared at " + n.info->spec.where.str() + "]");
}

void Runtime::drop(RtNode& n, const std::string& reason, std::uint64_t count, const std::string& detail) {
  auto& c = n.drops[reason];
  if (c == 0)
    SKYFIX_LOG_WARN("node '{}': dropped a packet: {}{} (further drops of this kind are counted in --stats)",
                    n.info->spec.name, reason, detail.empty() ? "" : " (" + detail + ")");
  c += count;
}

void Runtime::watch_silence(RtNode& n, Timestamp t) {
  for (auto& o : nodes_) {
    // `closed` and `last_out` change under the realtime executor's lock, as this runs;
    // `source_ended` does not (a source thread sets it), so it is not read here.
    if (!o.is_source || o.closed || &o == &n) continue;
    const auto& outputs = o.info->contract().outputs;
    for (std::size_t p = 0; p < o.last_out.size(); ++p) {
      if (o.silent[p] || o.last_out[p] == kTimestampMin || t - o.last_out[p] <= silence_timeout_) continue;
      o.silent[p] = 1;
      const std::uint64_t k = ++o.silences[outputs[p].name];
      if (k <= static_cast<std::uint64_t>(BadInputLog::kLogged))
        SKYFIX_LOG_WARN("source '{}' output '{}' has been silent for {:.1f} s (sensor time; the run goes on without "
                        "it){}",
                        o.info->spec.name, outputs[p].name, ns_to_seconds(t - o.last_out[p]),
                        k == static_cast<std::uint64_t>(BadInputLog::kLogged) ? "; further silences are counted in --stats"
                                                                                 : "");
    }
  }
}

void Runtime::open_all() {
  for (auto& n : nodes_) {
    try {
      n.node->open();
    } catch (const std::exception& e) {
      rethrow(n, "open", e);
    }
  }
  for (auto& r : nodes_) {
    if (!r.is_recorder) continue;
    for (auto& n : nodes_) {
      if (&n == &r) continue;
      const auto& outputs = n.info->contract().outputs;
      for (std::size_t o = 0; o < outputs.size(); ++o) {
        int channel = -1;
        try {
          channel = r.node->record_port({n.info->spec.name, n.info->spec.type, outputs[o].name, n.info->output_types[o]});
        } catch (const std::exception& e) {
          rethrow(r, "open", e);
        }
        if (channel >= 0) n.recorded_by[o].push_back({r.index, channel});
      }
    }
  }
}

void Runtime::deliver_feedback(RtNode& n, const Mail& mail, int thread) {
  if (mail.empty()) return;
  try {
    timed(
        n, thread,
        [&] {
          for (const auto& [port, p] : mail) n.node->feedback(port, p);
        },
        false);
  } catch (const std::exception& e) {
    rethrow(n, "feedback", e);
  }
}

void Runtime::refill(RtNode& n) {
  n.lookahead.clear();
  while (!n.source_ended && n.lookahead.empty()) {
    if (ending()) {
      n.source_ended = true;
      break;
    }
    bool more = false;
    try {
      timed(n, 0, [&] { more = n.node->produce(*n.out); });
    } catch (const std::exception& e) {
      rethrow(n, "produce", e);
    }
    auto& pending = n.out->pending();
    const Timestamp promised = n.out->take_promise();
    if (pending.empty() && promised > n.last_batch_ts && promised != kTimestampDone) {
      // A bound without a packet: published like a batch's timestamp, with nothing to route.
      n.last_batch_ts = n.next_ts = promised;
      if (!more) n.source_ended = true;
      return;
    }
    if (!pending.empty()) {
      const Timestamp t = pending.front().second.timestamp();
      bool same = true;
      for (const auto& [_, p] : pending) same &= p.timestamp() == t;
      if (!same)
        throw Error("source '" + n.info->spec.name + "' (" + n.info->spec.type +
                    ") emitted packets of different timestamps in one produce() call; emit one timestamp per call");
      // A source on a loop publishes its bound past each batch, so its batches must strictly increase.
      if (t < n.last_batch_ts || (n.has_feedback && t == n.last_batch_ts)) {
        drop(n, "source timestamp went backwards (or before its promise)", pending.size(),
             std::to_string(t) + " ns after " + std::to_string(n.last_batch_ts) + " ns");
        pending.clear();
      } else {
        n.lookahead.swap(pending);
        n.last_batch_ts = n.next_ts = t;
      }
    }
    if (!more) n.source_ended = true;
  }
  if (n.lookahead.empty()) n.next_ts = kTimestampDone;
}

RunStats Runtime::finish(double wall_s, bool stopped) {
  for (auto& n : nodes_) {
    if (!n.is_recorder) continue;
    try {
      timed(n, 0, [&] { n.node->close(*n.out); }, false);
    } catch (const std::exception& e) {
      rethrow(n, "close", e);
    }
    n.out->pending().clear();
  }
  RunStats s;
  s.wall_s = wall_s;
  s.stopped = stopped;
  for (auto& n : nodes_) {
    NodeRunStats ns;
    ns.name = n.info->spec.name;
    ns.type = n.info->spec.type;
    ns.calls = n.calls;
    ns.packets_out = n.packets_out;
    ns.drops = n.drops;
    ns.skipped = n.bad_input->counts();
    ns.skipped_examples = n.bad_input->examples();
    ns.silences = n.silences;
    ns.late_batches = n.late_batches;
    ns.max_late_ms = n.max_late_ms;
    ns.stalls = n.stalls;
    const auto& inputs = n.info->contract().inputs;
    for (std::size_t i = 0; i < n.inputs.size(); ++i) {
      const auto& c = n.inputs.counters(i);
      ns.packets_in += c.received;
      if (c.dropped_queue_full) ns.drops["queue full on '" + inputs[i].name + "'"] += c.dropped_queue_full;
      if (c.dropped_sync_incomplete)
        ns.drops["sync set incomplete on '" + inputs[i].name + "'"] += c.dropped_sync_incomplete;
      if (c.interpolate_missing) ns.unmatched["'" + inputs[i].name + "'"] += c.interpolate_missing;
      ns.queue_high_water[inputs[i].name] = c.high_water;
    }
    n.latency.fill(ns);
    s.nodes.push_back(std::move(ns));
  }
  for (const auto& ns : s.nodes) {
    for (const auto& [reason, count] : ns.drops) SKYFIX_LOG_DEBUG("node '{}': {} x {}", ns.name, count, reason);
    if (ns.skipped.empty()) continue;
    std::uint64_t total = 0;
    std::string what;
    for (const auto& [reason, count] : ns.skipped) {
      total += count;
      what += (what.empty() ? "" : ", ") + std::to_string(count) + " " + reason;
    }
    SKYFIX_LOG_WARN("node '{}' skipped {} record{} it could not use: {} (--stats lists them)", ns.name, total,
                    total == 1 ? "" : "s", what);
  }

  if (!options_.trace_path.empty()) write_chrome_trace(options_.trace_path, nodes_, trace_);
  return s;
}

}  // namespace detail

namespace {
RunStats execute(detail::Runtime& rt, const Graph& graph) {
  if (graph.executor().type == "realtime") return detail::run_realtime(rt, graph.executor());
  return detail::run_replay(rt);
}
}  // namespace

RunStats run_graph(const Graph& graph, const RunOptions& options) {
  detail::Runtime rt(graph, options);
  rt.open_all();
  return execute(rt, graph);
}

std::vector<RunStats> run_graphs(const std::vector<const Graph*>& graphs, const RunOptions& options) {
  if (graphs.size() == 1) return {run_graph(*graphs[0], options)};
  // One stop flag for the group: set by the caller's flag (polled) or by a failing graph.
  std::atomic<bool> group_stop{false};
  std::vector<std::unique_ptr<detail::Runtime>> runtimes;
  for (std::size_t i = 0; i < graphs.size(); ++i) {
    RunOptions o = options;
    o.stop = &group_stop;
    if (i > 0 && !o.trace_path.empty()) {
      const std::filesystem::path p(o.trace_path);
      o.trace_path = (p.parent_path() / (p.stem().string() + "." + std::to_string(i) + p.extension().string())).string();
    }
    runtimes.push_back(std::make_unique<detail::Runtime>(*graphs[i], o));
  }
  for (auto& rt : runtimes) rt->open_all();
  std::vector<RunStats> results(graphs.size());
  std::vector<std::exception_ptr> errors(graphs.size());
  std::atomic<std::size_t> running{graphs.size()};
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < graphs.size(); ++i)
    threads.emplace_back([&, i] {
      try {
        results[i] = execute(*runtimes[i], *graphs[i]);
      } catch (...) {
        errors[i] = std::current_exception();
        group_stop = true;
      }
      --running;
    });
  while (running > 0) {
    if (options.stop && options.stop->load()) group_stop = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (auto& t : threads) t.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
  return results;
}

}  // namespace skyfix
