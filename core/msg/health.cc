#include "skyfix/core/msg/health.h"

#include "skyfix/core/msg/csv_cells.h"

namespace skyfix {

void msg::HealthOptions::declare(Schema<HealthOptions>& s) {
  s.param("rate_hz", &HealthOptions::rate_hz)
      .range(0.01, 100)
      .unit("Hz")
      .doc("reports per second: of wall-clock time in the realtime executor, of sensor time in replay");
  s.param("pose_from", &HealthOptions::pose_from)
      .doc("the node whose PoseEstimate status is the report's localization status (empty: the last node in the graph "
           "that emits poses)");
}

void MessageTraits<msg::Health>::csv_header(std::vector<std::string>& c) {
  c.insert(c.end(), {"wall_s", "status", "late_batches", "node", "rate_hz", "in_hz", "p50_ms", "p99_ms", "max_ms",
                     "queued", "drops", "skipped", "since_output_s", "stalled"});
}

// csv_sink writes a message whose cells are k times its columns as k rows (each after the
// packet's timestamp); a report with no nodes is one row with empty node cells.
void MessageTraits<msg::Health>::csv_row(const msg::Health& m, std::vector<std::string>& c) {
  const std::vector<std::string> lead(c.begin(), c.end());  // the sink's timestamp cell, when it put one there
  auto head = [&] {
    push_cells(c, {m.wall_s});
    c.push_back(m.status);
    push_cells(c, {double(m.late_batches)});
  };
  bool first = true;
  for (const auto& n : m.nodes) {
    if (!first) c.insert(c.end(), lead.begin(), lead.end());
    first = false;
    head();
    c.push_back(n.node);
    push_cells(c, {n.rate_hz, n.in_hz, n.p50_ms, n.p99_ms, n.max_ms, double(n.queued), double(n.drops),
                   double(n.skipped), n.since_output_s, double(n.stalled)});
  }
  if (m.nodes.empty()) {
    head();
    c.insert(c.end(), 10, "");
  }
}

void MessageTraits<msg::Health>::serialize(const msg::Health& m, WireWriter& w) {
  w.put<double>(m.wall_s);
  w.put_string(m.status);
  w.put_string(m.pose_node);
  w.put<std::uint64_t>(m.late_batches);
  w.put<std::uint32_t>(static_cast<std::uint32_t>(m.nodes.size()));
  for (const auto& n : m.nodes) {
    w.put_string(n.node);
    const double v[] = {n.rate_hz, n.in_hz, n.p50_ms, n.p99_ms, n.max_ms, n.since_output_s};
    w.put_doubles(v, 6);
    w.put<std::uint64_t>(n.queued);
    w.put<std::uint64_t>(n.drops);
    w.put<std::uint64_t>(n.skipped);
    w.put<std::uint8_t>(n.stalled ? 1 : 0);
  }
}

msg::Health MessageTraits<msg::Health>::deserialize(WireReader& r) {
  msg::Health m;
  m.wall_s = r.get<double>();
  m.status = r.get_string();
  m.pose_node = r.get_string();
  m.late_batches = r.get<std::uint64_t>();
  const auto count = r.get<std::uint32_t>();
  if (count > 100000) throw Error("Health on the wire claims " + std::to_string(count) + " nodes");
  m.nodes.resize(count);
  for (auto& n : m.nodes) {
    n.node = r.get_string();
    double v[6];
    r.get_doubles(v, 6);
    n.rate_hz = v[0], n.in_hz = v[1], n.p50_ms = v[2], n.p99_ms = v[3], n.max_ms = v[4], n.since_output_s = v[5];
    n.queued = r.get<std::uint64_t>();
    n.drops = r.get<std::uint64_t>();
    n.skipped = r.get<std::uint64_t>();
    n.stalled = r.get<std::uint8_t>() != 0;
  }
  return m;
}

}  // namespace skyfix
