// RunStats: the --stats table of a run and its counts (executor.h).
#include <fmt/format.h>

#include "skyfix/core/graph/executor.h"

namespace skyfix {

std::uint64_t RunStats::total_drops() const {
  std::uint64_t n = 0;
  for (const auto& s : nodes)
    for (const auto& [_, c] : s.drops) n += c;
  return n;
}

std::string RunStats::table() const {
  std::string out = fmt::format("{:<20} {:<16} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10}\n", "node", "type",
                                "calls", "in", "out", "p50_us", "p90_us", "p99_us", "max_us", "total_ms");
  for (const auto& n : nodes) {
    out += fmt::format("{:<20} {:<16} {:>9} {:>9} {:>9} {:>9.1f} {:>9.1f} {:>9.1f} {:>9.1f} {:>10.2f}\n", n.name,
                       n.type, n.calls, n.packets_in, n.packets_out, n.p50_us, n.p90_us, n.p99_us, n.max_us,
                       n.total_ms);
  }
  bool header = false;
  for (const auto& n : nodes)
    for (const auto& [reason, count] : n.drops) {
      if (!header) out += "dropped packets:\n";
      header = true;
      out += fmt::format("  {:<20} {:>9}  {}\n", n.name, count, reason);
    }
  header = false;
  for (const auto& n : nodes)
    for (const auto& [reason, count] : n.skipped) {
      if (!header) out += "skipped bad input (on_bad_input = \"skip\"):\n";
      header = true;
      std::string first;
      if (auto it = n.skipped_examples.find(reason); it != n.skipped_examples.end()) {
        for (const auto& w : it->second) first += (first.empty() ? "" : ", ") + w;
        if (count > it->second.size()) first += ", ...";
      }
      out += fmt::format("  {:<20} {:>9}  {}: {}\n", n.name, count, reason, first);
    }
  header = false;
  for (const auto& n : nodes)
    for (const auto& [port, count] : n.silences) {
      if (!header) out += "silences longer than silence_timeout_s:\n";
      header = true;
      out += fmt::format("  {:<20} {:>9}  output {}\n", n.name, count, port);
    }
  if (realtime) {
    std::string q;
    for (const auto& n : nodes)
      for (const auto& [port, hw] : n.queue_high_water)
        if (hw > 1) q += fmt::format("  {:<20} {:>9}  input {}\n", n.name, hw, port);
    if (!q.empty()) out += "queue high water (packets):\n" + q;
    for (const auto& n : nodes)
      if (n.late_batches > 0)
        out += fmt::format("late source batches (> {:.0f} ms after due): {:<20} {:>9}  worst {:.0f} ms\n", kLateMs,
                           n.name, n.late_batches, n.max_late_ms);
    for (const auto& n : nodes)
      if (n.stalls > 0) out += fmt::format("stalls (watchdog_s): {:<20} {:>9}\n", n.name, n.stalls);
  }
  header = false;
  for (const auto& n : nodes)
    for (const auto& [port, count] : n.unmatched) {
      if (!header) out += "trigger times with nothing to interpolate (before or after the signal):\n";
      header = true;
      out += fmt::format("  {:<20} {:>9}  input {}\n", n.name, count, port);
    }
  out += fmt::format("wall time {:.3f} s{}\n", wall_s, stopped ? " (stopped early)" : "");
  return out;
}

}  // namespace skyfix
