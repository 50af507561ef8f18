// The engine end to end: input policies across rates, determinism, both executors, drops,
// clean stops and failures. Graphs are real configs over the io and testkit plugins.
#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <cmath>
#include <thread>

#include "skyfix/core/config/config.h"
#include "skyfix/core/graph/executor.h"
#include "skyfix/core/msg/health.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/udp.h"
#include "skyfix/test/kit/node_runner.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

using testing::TempDir;

RunStats run_text(const std::string& toml, const TempDir& dir, const RunOptions& opt = {}) {
  return testing::run_graph_text(toml, dir.path(), opt);
}
const NodeRunStats& node(const RunStats& s, const std::string& name) { return testing::node_stats(s, name); }

// 200 Hz IMU-like ramp (value = t), 10 Hz camera-like trigger that is not aligned with the IMU,
// and a 1 Hz GNSS-like ramp (value = 100 t) that stops after two samples.
const char* kMultiRate = R"(
[[node]]
name = "imu"
type = "signal_source"
rate_hz = 200
duration_s = 3
waveform = "ramp"

[[node]]
name = "camera"
type = "signal_source"
rate_hz = 10
start_s = 0.0123
duration_s = 2.95
waveform = "constant"
offset = 7

[[node]]
name = "gnss"
type = "signal_source"
rate_hz = 1
duration_s = 1.5
waveform = "ramp"
amplitude = 100

[[node]]
name = "probe"
type = "probe"
inputs = { trigger = "camera.out", interp = "imu.out", latest = "gnss.out" }

[[node]]
name = "out"
type = "csv_sink"
path = "probe.csv"
inputs = { in = "probe.out" }
)";

void expect_multi_rate_values(const std::filesystem::path& csv) {
  const CsvTable t = CsvTable::read(csv);
  ASSERT_EQ(t.rows(), 30u) << "one row per camera frame";
  for (std::size_t k = 0; k < t.rows(); ++k) {
    const Timestamp ts = 12300000 + Timestamp(k) * 100000000;
    const double t_s = ns_to_seconds(ts);
    SCOPED_TRACE("frame " + std::to_string(k));
    EXPECT_EQ(t.cell(k, 0), std::to_string(ts));
    EXPECT_EQ(*t.number(k, 2), 7.0) << "trigger value";
    EXPECT_NEAR(*t.number(k, 3), t_s, 1e-12) << "IMU interpolated at the exposure time";
    EXPECT_EQ(*t.number(k, 4), t_s < 1.0 ? 0.0 : 100.0) << "latest GNSS at or before the frame";
  }
}

}  // namespace

TEST(Engine, MultiRateInterpolateAndLatestGiveExactValuesAtEachCameraTimestamp) {
  TempDir dir("multirate");
  const RunStats s = run_text(kMultiRate, dir);
  expect_multi_rate_values(dir / "probe.csv");
  EXPECT_EQ(node(s, "gnss").packets_out, 2u) << "the GNSS source stopped early";
  EXPECT_EQ(node(s, "probe").calls, 30u);
  EXPECT_EQ(s.total_drops(), 0u);
}

TEST(Engine, RealtimeLosslessGivesTheSameOutputAsReplay) {
  TempDir a("replay"), b("realtime");
  run_text(kMultiRate, a);
  run_text(std::string("[executor]\ntype = \"realtime\"\nspeed = 0\ndrop_policy = \"block\"\nthreads = 2\n") +
               kMultiRate,
           b);
  expect_multi_rate_values(b / "probe.csv");
  EXPECT_EQ(testing::read_file(a / "probe.csv"), testing::read_file(b / "probe.csv"));
}

TEST(Engine, ReplayIsDeterministicByteForByte) {
  TempDir dir("determinism");
  // A multi-rate CSV log with blank cells, read back, resampled and written out on two sinks.
  std::string log = "timestamp_ns,v,lat,lon,alt\n";
  for (int i = 0; i < 500; ++i) {
    log += std::to_string(i * 7000000LL) + "," + std::to_string(std::sin(i * 0.1)) + ",";
    log += i % 10 == 0 ? std::to_string(47.0 + i * 1e-6) + "," + std::to_string(8.5 - i * 1e-6) + ",400\n" : ",,\n";
  }
  dir.write("log.csv", log);
  const std::string cfg = R"(
[[node]]
name = "log"
type = "csv_log"
path = "log.csv"
scalar = ["v"]
gnss = ["lat", "lon", "alt"]

[[node]]
name = "cam"
type = "signal_source"
rate_hz = 30
duration_s = 3.4

[[node]]
name = "at_cam"
type = "resample"
inputs = { trigger = "cam.out", signal = "log.gnss" }

[[node]]
name = "probe"
type = "probe"
inputs = { trigger = "cam.out", interp = "log.scalar", latest = "log.scalar" }

[[node]]
name = "gnss_out"
type = "csv_sink"
path = "OUT_gnss.csv"
inputs = { in = "at_cam.out" }

[[node]]
name = "probe_out"
type = "csv_sink"
path = "OUT_probe.csv"
inputs = { in = "probe" }
)";
  auto with = [&](const std::string& tag) {
    std::string c = cfg;
    for (std::size_t p; (p = c.find("OUT_")) != std::string::npos;) c.replace(p, 4, tag + "_");
    return c;
  };
  run_text(with("first"), dir);
  run_text(with("second"), dir);
  const std::string g1 = testing::read_file(dir / "first_gnss.csv"), g2 = testing::read_file(dir / "second_gnss.csv");
  const std::string p1 = testing::read_file(dir / "first_probe.csv"), p2 = testing::read_file(dir / "second_probe.csv");
  EXPECT_GT(g1.size(), 1000u);
  EXPECT_GT(p1.size(), 1000u);
  EXPECT_EQ(g1, g2);
  EXPECT_EQ(p1, p2);
}

TEST(Engine, SilentNodeDoesNotHangItsConsumers) {
  for (const char* executor : {"replay", "realtime"}) {
    SCOPED_TRACE(executor);
    TempDir dir("silent");
    const RunStats s = run_text(std::string("[executor]\ntype = \"") + executor + "\"\nspeed = 20\n" + R"(
[[node]]
name = "imu"
type = "signal_source"
rate_hz = 200
duration_s = 2
[[node]]
name = "camera"
type = "signal_source"
rate_hz = 10
duration_s = 2
[[node]]
name = "silent"
type = "drop_all"
inputs = { in = "imu" }
[[node]]
name = "probe"
type = "probe"
inputs = { trigger = "camera", interp = "silent", latest = "silent" }
[[node]]
name = "out"
type = "csv_sink"
path = "p.csv"
inputs = { in = "probe" }
)",
                                dir);
    const CsvTable t = CsvTable::read(dir / "p.csv");
    EXPECT_EQ(t.rows(), 20u);
    EXPECT_EQ(node(s, "silent").packets_out, 0u);
    for (std::size_t r = 0; r < t.rows(); ++r) EXPECT_FALSE(t.number(r, 3).has_value());
  }
}

TEST(Engine, SyncJoinsCommonTimestampsAndCountsTheRest) {
  TempDir dir("sync");
  const RunStats s = run_text(R"(
[[node]]
name = "fast"
type = "signal_source"
rate_hz = 10
duration_s = 2
[[node]]
name = "slow"
type = "signal_source"
rate_hz = 5
duration_s = 2
[[node]]
name = "join"
type = "sync_pair"
inputs = { a = "fast", b = "slow" }
[[node]]
name = "sink"
type = "null_sink"
inputs = { in = "join" }
)",
                              dir);
  EXPECT_EQ(node(s, "join").calls, 10u);
  EXPECT_EQ(node(s, "join").drops.at("sync set incomplete on 'a'"), 10u);
}

TEST(Engine, SyncToleranceJoinsStreamsWhoseClocksDifferByLessThanIt) {
  // Two 10 Hz streams 3 ms apart: with equal timestamps nothing joins; within 5 ms every pair.
  const std::string text = R"(
[[node]]
name = "left"
type = "signal_source"
rate_hz = 10
duration_s = 2
[[node]]
name = "right"
type = "signal_source"
rate_hz = 10
duration_s = 2
start_s = 0.003
[[node]]
name = "join"
type = "sync_pair"
inputs = { a = "left", b = "right" }
TOLERANCE
[[node]]
name = "sink"
type = "null_sink"
inputs = { in = "join" }
)";
  auto with = [&](const std::string& line) {
    std::string t = text;
    return t.replace(t.find("TOLERANCE"), 9, line);
  };
  TempDir d1("sync_exact"), d2("sync_tol");
  EXPECT_EQ(node(run_text(with(""), d1), "join").calls, 0u);
  const RunStats s = run_text(with("sync_tolerance_s = 0.005"), d2);
  EXPECT_EQ(node(s, "join").calls, 20u);
  EXPECT_EQ(node(s, "join").drops.count("sync set incomplete on 'a'"), 0u);
}

TEST(Engine, RealtimeDropOldestCountsEveryDroppedPacket) {
  TempDir dir("drops");
  const RunStats s = run_text(R"(
[executor]
type = "realtime"
speed = 1
queue_size = 4
drop_policy = "drop_oldest"
[[node]]
name = "src"
type = "signal_source"
rate_hz = 1000
duration_s = 0.2
[[node]]
name = "slow"
type = "slow"
delay_ms = 5
inputs = { in = "src" }
[[node]]
name = "sink"
type = "null_sink"
inputs = { in = "slow" }
)",
                              dir);
  const auto& slow = node(s, "slow");
  const std::uint64_t dropped = slow.drops.count("queue full on 'in'") ? slow.drops.at("queue full on 'in'") : 0;
  EXPECT_EQ(slow.packets_in, 200u);
  EXPECT_GT(dropped, 0u) << "a 5 ms node cannot keep up with 1 kHz";
  EXPECT_EQ(slow.calls + dropped, 200u) << "every packet is either processed or counted as dropped";
  EXPECT_EQ(node(s, "sink").packets_in, slow.calls);
}

TEST(Engine, RealtimeBlockPolicyLosesNothing) {
  TempDir dir("block");
  const RunStats s = run_text(R"(
[executor]
type = "realtime"
speed = 0
queue_size = 2
drop_policy = "block"
[[node]]
name = "src"
type = "signal_source"
rate_hz = 1000
duration_s = 0.1
[[node]]
name = "slow"
type = "slow"
delay_ms = 0.5
inputs = { in = "src" }
[[node]]
name = "sink"
type = "null_sink"
inputs = { in = "slow" }
)",
                              dir);
  EXPECT_EQ(node(s, "slow").calls, 100u);
  EXPECT_EQ(node(s, "sink").packets_in, 100u);
  EXPECT_EQ(s.total_drops(), 0u);
}

TEST(Engine, StopRequestEndsTheRunCleanlyThroughClose) {
  for (const char* executor : {"replay", "realtime"}) {
    SCOPED_TRACE(executor);
    TempDir dir("stop");
    std::atomic<bool> stop{false};
    RunOptions opt;
    opt.stop = &stop;
    // Stop once rows are on disk (flush_every = 1), however slow this build is.
    std::thread stopper([&] {
      for (int i = 0; i < 3000 && !stop; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        if (testing::read_file(dir / "out.csv").size() > 100) break;
      }
      stop = true;
    });
    const RunStats s = run_text(std::string("[executor]\ntype = \"") + executor + "\"\n" + R"(
[[node]]
name = "src"
type = "signal_source"
rate_hz = 100
duration_s = 100000
[[node]]
name = "slow"
type = "slow"
delay_ms = 0.2
inputs = { in = "src" }
[[node]]
name = "out"
type = "csv_sink"
path = "out.csv"
flush_every = 1
inputs = { in = "slow" }
)",
                                dir, opt);
    stopper.join();
    EXPECT_TRUE(s.stopped);
    const CsvTable t = CsvTable::read(dir / "out.csv");  // complete rows only, or this throws
    EXPECT_GT(t.rows(), 0u);
    EXPECT_EQ(t.rows(), node(s, "out").packets_in) << "everything that reached the sink was written";
  }
}

TEST(Engine, NodeFailureStopsTheRunAndNamesTheNode) {
  for (const char* executor : {"replay", "realtime"}) {
    SCOPED_TRACE(executor);
    TempDir dir("fail");
    try {
      run_text(std::string("[executor]\ntype = \"") + executor + "\"\nspeed = 0\n" + R"(
[[node]]
name = "src"
type = "signal_source"
rate_hz = 100
duration_s = 10
[[node]]
name = "flaky"
type = "slow"
delay_ms = 0
fail_after = 3
inputs = { in = "src" }
)",
               dir);
      FAIL() << "expected an error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("node 'flaky' (slow) failed in process: failing on purpose at packet 3"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(Engine, TraceHasOneCompleteEventPerNodeCallAndClose) {
  TempDir dir("trace");
  RunOptions opt;
  opt.trace_path = (dir / "trace.json").string();
  opt.measure_latency = true;
  const RunStats s = run_text(kMultiRate, dir, opt);
  const std::string trace = testing::read_file(dir / "trace.json");
  std::size_t events = 0;
  for (std::size_t p = 0; (p = trace.find("\"ph\":\"X\"", p)) != std::string::npos; ++p) ++events;
  std::uint64_t calls = 0;
  for (const auto& n : s.nodes) calls += n.calls;
  EXPECT_EQ(events, calls + s.nodes.size()) << "every produce/process call, plus one close() per node";
  EXPECT_EQ(trace.rfind("{\"traceEvents\":[", 0), 0u);
  EXPECT_GT(node(s, "probe").p50_us, 0.0);
}

TEST(Engine, TwoGraphsJoinedByAUdpLinkOnLoopback) {
  testing::ensure_plugins_loaded();
  TempDir dir("link");
  // A free port: bind to port 0, read it, release it.
  int port = 0;
  {
    UdpSocket probe;
    probe.bind("127.0.0.1", 0);
    port = probe.port();
  }
  const std::string p = std::to_string(port);
  Diagnostics d;
  auto receiver_spec = parse_config(R"(
[[node]]
name = "link"
type = "udp_source"
port = )" + p + R"(
message = "Scalar"
idle_timeout_s = 20
[[node]]
name = "doubled"
type = "probe"
inputs = { trigger = "link.out" }
[[node]]
name = "out"
type = "csv_sink"
path = "received.csv"
inputs = { in = "doubled" }
)",
                                    "receiver.toml", dir.path(), d);
  auto sender_spec = parse_config(R"(
[executor]
type = "realtime"
speed = 20
[[node]]
name = "src"
type = "signal_source"
rate_hz = 50
duration_s = 2
waveform = "ramp"
[[node]]
name = "link"
type = "udp_sink"
port = )" + p + R"(
inputs = { in = "src" }
)",
                                  "sender.toml", dir.path(), d);
  auto receiver = Graph::build(receiver_spec, NodeRegistry::global(), d);
  auto sender = Graph::build(sender_spec, NodeRegistry::global(), d);
  ASSERT_TRUE(receiver && sender) << d.str();
  const auto results = run_graphs({receiver.get(), sender.get()});
  const CsvTable t = CsvTable::read(dir / "received.csv");
  ASSERT_EQ(t.rows(), 100u) << "every packet crossed the link; the sender's end-of-stream ended the receiver";
  for (std::size_t r = 0; r < t.rows(); ++r) {
    EXPECT_EQ(t.cell(r, 0), std::to_string(Timestamp(r) * 20000000)) << "sender's timestamps kept";
    EXPECT_NEAR(*t.number(r, 2), ns_to_seconds(Timestamp(r) * 20000000), 1e-12) << "payload intact";
  }
}

TEST(Engine, LinkOutputIsTypedByItsMessageParameter) {
  testing::ensure_plugins_loaded();
  Diagnostics d;
  auto spec = parse_config(R"(
[[node]]
name = "link"
type = "udp_source"
message = "GnssFix"
[[node]]
name = "p"
type = "probe"
inputs = { trigger = "link.out" }
)",
                           "g.toml", ".", d);
  EXPECT_EQ(Graph::build(spec, NodeRegistry::global(), d), nullptr);
  EXPECT_NE(d.str().find("expects Scalar, but output 'out' of node 'link' (udp_source) produces GnssFix"),
            std::string::npos)
      << d.str();
}

}  // namespace skyfix

namespace skyfix {

// A sensor that goes silent: one warning when its silence passes silence_timeout_s, a count
// in the stats, and its consumer goes on with the other stream. In both executors; in the
// realtime one the watch runs under the executor's lock, from every source thread (this test
// is in `make test-tsan`), and unpaced sources make the count timing-dependent.
TEST(Engine, ASilentSensorWarnsOnceAndItsConsumerGoesOn) {
  TempDir dir("silence");
  std::string fast = "timestamp_ns,v\n", slow = "timestamp_ns,v\n";
  for (int i = 0; i < 200; ++i) fast += std::to_string(Timestamp(i) * 100000000) + "," + std::to_string(i) + "\n";
  for (int i = 0; i < 20; ++i)
    if (i < 5 || i >= 15) slow += std::to_string(Timestamp(i) * 1000000000) + "," + std::to_string(i) + "\n";
  dir.write("fast.csv", fast);
  dir.write("slow.csv", slow);
  const std::string graph = R"(
[[node]]
name = "fast"
type = "csv_log"
path = "fast.csv"
scalar = ["v"]
[[node]]
name = "slow"
type = "csv_log"
path = "slow.csv"
scalar = ["v"]
[[node]]
name = "probe"
type = "probe"
inputs = { trigger = "fast.scalar", latest = "slow.scalar" }
)";
  const RunStats replay = run_text(graph, dir);
  EXPECT_EQ(node(replay, "probe").packets_out, 200u) << "every trigger, through the silence";
  EXPECT_EQ(node(replay, "slow").silences.at("scalar"), 1u) << replay.table();
  EXPECT_EQ(node(replay, "fast").silences.size(), 0u);
  EXPECT_NE(replay.table().find("silences longer than silence_timeout_s"), std::string::npos);
  const RunStats rt = run_text("[executor]\ntype = \"realtime\"\nspeed = 0\ndrop_policy = \"block\"\n" + graph, dir);
  EXPECT_EQ(node(rt, "probe").packets_out, 200u);
  EXPECT_TRUE(rt.realtime);
}

// The health node: the realtime executor reports each node's rate, step times, queue and the
// watchdog's verdict at its rate (wall clock), and once more at the end; csv_sink writes one
// row per node per report.
TEST(Engine, HealthReportsEachNodeAtItsRateAndTheWatchdogFlagsAStall) {
  TempDir dir("health");
  const std::string graph = R"(
[executor]
type = "realtime"
speed = 1
watchdog_s = 0.5
[[node]]
name = "src"
type = "signal_source"
rate_hz = 20
duration_s = 3
[[node]]
name = "work"
type = "slow"
delay_ms = 1
inputs = { in = "src" }
[[node]]
name = "once"
type = "decimate"
every = 1000
inputs = { in = "src" }
[[node]]
name = "stuck"
type = "slow"
delay_ms = 1500
inputs = { in = "once" }
[[node]]
name = "out"
type = "null_sink"
inputs = { in = "work" }
[[node]]
name = "health"
type = "health"
rate_hz = 2
[[node]]
name = "health_log"
type = "csv_sink"
path = "health.csv"
inputs = { in = "health" }
)";
  const RunStats rt = run_text(graph, dir);
  const CsvTable h = CsvTable::read(dir / "health.csv");
  const int node_col = h.require_column("node"), rate_col = h.require_column("rate_hz"),
            p50_col = h.require_column("p50_ms"), stalled_col = h.require_column("stalled"),
            wall_col = h.require_column("wall_s");
  std::map<std::string, int> rows;
  std::vector<double> src_rates, work_p50;
  bool stuck_flagged = false;
  for (std::size_t i = 0; i < h.rows(); ++i) {
    const std::string n = h.cell(i, node_col);
    ++rows[n];
    if (n == "src" && *h.number(i, wall_col) > 1.0 && *h.number(i, wall_col) < 2.9) src_rates.push_back(*h.number(i, rate_col));
    if (n == "work" && h.number(i, p50_col)) work_p50.push_back(*h.number(i, p50_col));
    if (n == "stuck" && *h.number(i, stalled_col) == 1) stuck_flagged = true;
  }
  // 3 s of data (plus 1.5 s for the stuck node's last step) at 2 reports per second, and a last one.
  EXPECT_GE(rows["src"], 6) << rt.table();
  EXPECT_EQ(rows["src"], rows["work"]) << "one row per node per report";
  EXPECT_EQ(rows["src"], rows["stuck"]);
  EXPECT_EQ(rows.count("health"), 0u) << "the health node does not report on itself";
  ASSERT_FALSE(src_rates.empty());
  for (double r : src_rates) EXPECT_NEAR(r, 20, 6) << "packets per wall second of a 20 Hz source at speed 1";
  ASSERT_FALSE(work_p50.empty());
  for (double ms : work_p50) EXPECT_NEAR(ms, 1.1, 1.0) << "its step sleeps 1 ms";
  EXPECT_TRUE(stuck_flagged) << "a 1.5 s step is a stall under watchdog_s = 0.5";
  EXPECT_GE(node(rt, "stuck").stalls, 1u);
  EXPECT_EQ(node(rt, "work").stalls, 0u);
  EXPECT_NE(rt.table().find("stalls (watchdog_s)"), std::string::npos) << rt.table();
}

TEST(Engine, HealthInReplayReportsPerSensorPeriod) {
  TempDir dir("health_replay");
  const RunStats rs = run_text(R"(
[[node]]
name = "src"
type = "signal_source"
rate_hz = 100
duration_s = 10
[[node]]
name = "out"
type = "null_sink"
inputs = { in = "src" }
[[node]]
name = "health"
type = "health"
rate_hz = 1
[[node]]
name = "health_log"
type = "csv_sink"
path = "health.csv"
inputs = { in = "health" }
)", dir);
  const CsvTable h = CsvTable::read(dir / "health.csv");
  EXPECT_EQ(h.rows(), 3u * 10) << "3 nodes (src, out, health_log) x (9 reports at 1..9 s of sensor time + 1 at the end)";
  EXPECT_EQ(node(rs, "health_log").packets_in, 10u);
}

// A report crosses a udp link (udp_sink/udp_source carry any type with a wire form) intact.
TEST(Engine, HealthReportsHaveAWireForm) {
  msg::Health h;
  h.wall_s = 12.5;
  h.status = "ok";
  h.pose_node = "fusion";
  h.late_batches = 3;
  msg::NodeHealth n;
  n.node = "camera";
  n.rate_hz = 10;
  n.in_hz = 0;
  n.p50_ms = 5.1;
  n.queued = 2;
  n.drops = 7;
  n.stalled = true;
  h.nodes = {n, n};
  h.nodes[1].node = "map";
  const MessageType* t = message_type<msg::Health>();
  ASSERT_TRUE(t->serialize && t->deserialize && t->csv_multi_row);
  std::string bytes;
  t->serialize(&h, bytes);
  const auto back = std::static_pointer_cast<const msg::Health>(t->deserialize(bytes.data(), bytes.size()));
  EXPECT_EQ(back->status, "ok");
  EXPECT_EQ(back->pose_node, "fusion");
  EXPECT_EQ(back->late_batches, 3u);
  ASSERT_EQ(back->nodes.size(), 2u);
  EXPECT_EQ(back->nodes[1].node, "map");
  EXPECT_EQ(back->nodes[0].p50_ms, 5.1);
  EXPECT_EQ(back->nodes[0].drops, 7u);
  EXPECT_TRUE(back->nodes[0].stalled);
  EXPECT_TRUE(std::isnan(back->nodes[0].since_output_s));
  EXPECT_THROW(t->deserialize(bytes.data(), bytes.size() - 3), Error) << "a cut datagram";
}

TEST(Engine, ASecondHealthNodeIsRefused) {
  TempDir dir("health_two");
  EXPECT_THROW(run_text(R"(
[[node]]
name = "src"
type = "signal_source"
[[node]]
name = "a"
type = "health"
[[node]]
name = "b"
type = "health"
)", dir),
               Error);
}

}  // namespace skyfix
