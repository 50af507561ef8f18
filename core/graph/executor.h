// Running a graph.
//
//   auto graph = Graph::build(spec, NodeRegistry::global(), diagnostics);
//   RunStats stats = run_graph(*graph, RunOptions{});
//
// The graph's [executor] table picks the executor:
//   replay    one thread, global timestamp order. Deterministic: the same inputs give
//             bit-identical outputs. Tests, benchmarks and batch jobs use it.
//   realtime  a worker pool for nodes and one thread per source. Sources are paced by the
//             wall clock times `speed` (0: unpaced). Each input port has a bounded queue;
//             when one is full, drop_oldest discards its oldest packet (counted) and block
//             makes the sources wait (lossless).
// Both executors advance timestamp bounds, end when every source has ended and every queue
// has drained, call close() on every node, and stop early (cleanly, through close()) when
// RunOptions::stop is set, e.g. by Ctrl-C.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "skyfix/core/graph/graph.h"

namespace skyfix {

struct RunOptions {
  bool measure_latency = false;         // time every process() call (for --stats)
  std::string trace_path;               // write a Chrome trace (chrome://tracing, Perfetto) here
  const std::atomic<bool>* stop = nullptr;  // set to end the run early
};

struct NodeRunStats {
  std::string name, type;
  std::uint64_t calls = 0;                 // produce() or process() calls (close() not counted)
  std::uint64_t packets_in = 0, packets_out = 0;
  std::map<std::string, std::uint64_t> drops;  // reason -> count of packets lost
  // Trigger times at which an interpolate input had no sample on one side (before the
  // signal started, or after it ended): not a loss, the slot was just empty.
  std::map<std::string, std::uint64_t> unmatched;
  // Records the node could not use and skipped (on_bad_input = "skip"): reason -> count, and
  // the first few of each (files, "file:line").
  std::map<std::string, std::uint64_t> skipped;
  std::map<std::string, std::vector<std::string>> skipped_examples;
  // Sources: output port -> times it fell silent for longer than [executor] silence_timeout_s.
  std::map<std::string, std::uint64_t> silences;
  std::map<std::string, std::size_t> queue_high_water;  // input port -> the most packets queued at once
  // Realtime sources: batches routed more than kLateMs after they were due (the executor or the
  // source could not keep the pace: a deadline miss), and the worst lateness.
  std::uint64_t late_batches = 0;
  double max_late_ms = 0;
  // Realtime: times the watchdog found it stalled ([executor] watchdog_s).
  std::uint64_t stalls = 0;
  double p50_us = 0, p90_us = 0, p99_us = 0, max_us = 0, total_ms = 0;  // with measure_latency
};

struct RunStats {
  std::vector<NodeRunStats> nodes;  // in topological order
  double wall_s = 0;
  bool stopped = false;             // ended by a stop request
  bool realtime = false;            // run by the realtime executor (the table adds queues and lateness)
  static constexpr double kLateMs = 50;  // a realtime batch routed later than this after it was due is late
  std::uint64_t total_drops() const;
  std::string table() const;        // the --stats table
};

// Creates the nodes (configure), opens them, runs to the end and closes them.
// Throws skyfix::Error naming the node when a node fails.
RunStats run_graph(const Graph& graph, const RunOptions& options = {});

// Several graphs in one process, joined by link nodes (udp_sink -> udp_source): every graph
// is configured and opened before any starts, then each runs on its own thread with its own
// executor. When one fails, the others are stopped (cleanly) and the first error is thrown.
// With a trace path, graph i > 0 writes "<stem>.<i><ext>".
std::vector<RunStats> run_graphs(const std::vector<const Graph*>& graphs, const RunOptions& options = {});

}  // namespace skyfix
