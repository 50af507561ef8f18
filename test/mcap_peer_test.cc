// What McapWriter (sensors/io/mcap_writer.h) and mcap_sink write, read back by an independent
// reader: the @mcap/core package from npm, run by node (scripts/mcap/read.mjs, installed by
// scripts/mcap/install.sh into the build tree; not vendored). Through the summary and index and
// as a stream, with every CRC checked. And foxglove_server, spoken to by @foxglove/ws-protocol's
// client (scripts/mcap/ws_client.mjs).
#include <gtest/gtest.h>

#include <sys/resource.h>

#include <csignal>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include <thread>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/mcap_reader.h"
#include "skyfix/sensors/io/mcap_writer.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

const std::string kSrc = SKYFIX_SOURCE_DIR;
const std::string kBin = SKYFIX_BIN_DIR;

class McapPeer : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const testing::ShellResult s = testing::run_shell(kSrc + "/scripts/mcap/install.sh " + kBin + "/../test-peers/mcap");
    installed_ = s.code == 0;
    why_ = s.output;
  }
  void SetUp() override {
    if (!installed_) GTEST_FAIL() << "the MCAP peer (npm @mcap/core) did not install: " << why_;
  }
  // The peer's reading: the summary line's fields, and one row per message.
  struct Reading {
    std::map<std::string, std::string> summary;
    std::vector<std::vector<std::string>> messages;
    std::string output;
    int code = 0;
  };
  static Reading read(const std::filesystem::path& f) {
    Reading r;
    const testing::ShellResult s =
        testing::run_shell("node " + kBin + "/../test-peers/mcap/read.mjs --lines " + f.string() + " 2>&1");
    r.code = s.code;
    r.output = s.output;
    std::istringstream in(s.output);
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("summary ", 0) == 0) {
        for (const auto& kv : split(line.substr(8), ' ')) {
          const auto eq = kv.find('=');
          if (eq != std::string::npos) r.summary[kv.substr(0, eq)] = kv.substr(eq + 1);
        }
      } else if (!r.summary.empty()) {
        r.messages.push_back(split(line, '\t'));
      }
    }
    return r;
  }
  static bool installed_;
  static std::string why_;
};
bool McapPeer::installed_ = false;
std::string McapPeer::why_;

const char* kFixSchema =
    R"({"title":"foxglove.LocationFix","type":"object","properties":{"latitude":{"type":"number"},"longitude":{"type":"number"}}})";

// Many chunks, two schemas, three channels (one without a schema), every compression.
void write_flight(const std::filesystem::path& f, const std::string& compression, int n) {
  McapOptions o;
  o.compression = compression;
  o.chunk_bytes = 4096;
  McapWriter w(f, o);
  const auto fix = w.add_schema("foxglove.LocationFix", "jsonschema", kFixSchema);
  const auto health = w.add_schema("skyfix.Health", "jsonschema", R"({"type":"object"})");
  const auto a = w.add_channel("/vgps/fix", fix, "json");
  const auto b = w.add_channel("/health", health, "json", {{"node", "monitor"}});
  const auto c = w.add_channel("/raw", 0, "");
  for (int k = 0; k < n; ++k) {
    const std::uint64_t t = 1'000'000'000ULL + static_cast<std::uint64_t>(k) * 10'000'000ULL;
    const std::string j = "{\"latitude\":" + std::to_string(47.0 + k * 1e-5) + ",\"longitude\":8.5}";
    w.write(a, t, t, j.data(), j.size());
    if (k % 10 == 0) {
      const std::string h = "{\"k\":" + std::to_string(k) + "}";
      w.write(b, t, t, h.data(), h.size());
    }
    if (k % 100 == 0) {
      const std::string raw(17, static_cast<char>(k & 0xff));
      w.write(c, t + 1, t, raw.data(), raw.size());
    }
  }
  w.close();
}

TEST_F(McapPeer, EveryMessageBackInOrderWithItsTopicAndSchemaThroughTheIndexAndAsAStream) {
  testing::TempDir dir("mcap_peer");
  for (const std::string compression : {"", "zstd", "lz4"}) {
    const auto f = dir / ("flight_" + (compression.empty() ? std::string("none") : compression) + ".mcap");
    write_flight(f, compression, 2000);
    const Reading r = read(f);
    ASSERT_EQ(r.code, 0) << compression << ": " << r.output;
    const int expected = 2000 + 200 + 20;
    EXPECT_EQ(r.summary.at("messages"), std::to_string(expected)) << r.output.substr(0, 400);
    EXPECT_EQ(r.summary.at("read_messages"), std::to_string(expected));
    EXPECT_EQ(r.summary.at("stream_messages"), std::to_string(expected));
    EXPECT_EQ(r.summary.at("stream_done"), "true");
    EXPECT_EQ(r.summary.at("schemas"), "2");
    EXPECT_EQ(r.summary.at("channels"), "3");
    EXPECT_GT(std::stoi(r.summary.at("chunks")), 10) << compression;
    ASSERT_EQ(r.messages.size(), static_cast<std::size_t>(expected));
    // In log-time order; the fixes carry their schema and their data.
    long long last = 0;
    int fixes = 0;
    for (const auto& m : r.messages) {
      ASSERT_EQ(m.size(), 6u);
      const long long t = std::stoll(m[3]);
      EXPECT_GE(t, last);
      last = t;
      if (m[0] == "/vgps/fix") {
        EXPECT_EQ(m[1], "foxglove.LocationFix");
        EXPECT_EQ(m[2], "json");
        EXPECT_NE(m[5].find("\"longitude\":8.5"), std::string::npos) << m[5];
        ++fixes;
      } else if (m[0] == "/raw") {
        EXPECT_EQ(m[1], "");
        EXPECT_EQ(m[5], "17");
      }
    }
    EXPECT_EQ(fixes, 2000);
  }
}

// A full disk, as the file's size limit: the file ends at the last complete chunk and still has
// a valid summary of what it holds.
TEST_F(McapPeer, AFullDiskEndsTheFileWithAValidSummaryOfWhatWasWritten) {
  testing::TempDir dir("mcap_full");
  const auto f = dir / "full.mcap";
  std::uint64_t written = 0, dropped = 0;
  {
    std::signal(SIGXFSZ, SIG_IGN);
    rlimit old{};
    getrlimit(RLIMIT_FSIZE, &old);
    rlimit small = old;
    small.rlim_cur = 200 * 1024;
    setrlimit(RLIMIT_FSIZE, &small);
    McapOptions o;
    o.compression = "";
    o.chunk_bytes = 8192;
    o.reserve_bytes = 64 * 1024;
    McapWriter w(f, o);
    const auto s = w.add_schema("foxglove.LocationFix", "jsonschema", kFixSchema);
    const auto c = w.add_channel("/vgps/fix", s, "json");
    for (int k = 0; k < 20000; ++k) {
      const std::string j = "{\"latitude\":" + std::to_string(47.0 + k * 1e-5) + ",\"longitude\":8.5}";
      w.write(c, 1000 + k, 1000 + k, j.data(), j.size());
    }
    w.close();
    EXPECT_TRUE(w.failed());
    written = w.messages();
    dropped = w.dropped();
    setrlimit(RLIMIT_FSIZE, &old);
  }
  EXPECT_GT(written, 1000u);
  EXPECT_EQ(written + dropped, 20000u);
  const Reading r = read(f);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.summary.at("messages"), std::to_string(written));
  EXPECT_EQ(r.summary.at("read_messages"), std::to_string(written));
  EXPECT_EQ(r.summary.at("stream_done"), "true");
}


// The reader `skyfix report --mcap` uses (sensors/io/mcap_reader.h) reads what the writer wrote,
// for every compression, and a file cut short up to its last whole chunk.
TEST(McapReader, ReadsWhatTheWriterWroteAndAFileCutShortUpToItsLastChunk) {
  testing::TempDir dir("mcap_reader");
  for (const std::string how : {"", "zstd", "lz4"}) {
    const auto f = dir.path() / ("r" + how + ".mcap");
    {
      McapOptions o;
      o.compression = how;
      o.chunk_bytes = 4096;
      McapWriter w(f, o);
      const auto s = w.add_schema("skyfix.Scalar", "jsonschema", "{}");
      const auto a = w.add_channel("/a", s, "json"), b = w.add_channel("/b", s, "json");
      for (int i = 0; i < 1000; ++i) {
        const std::string j = "{\"value\":" + std::to_string(i) + "}";
        w.write(i % 2 ? b : a, std::uint64_t(i) * 1000, std::uint64_t(i) * 1000, j.data(), j.size());
      }
    }
    const auto msgs = read_mcap_messages(f, {"/b"});
    ASSERT_EQ(msgs.size(), 1u) << how;
    ASSERT_EQ(msgs.at("/b").size(), 500u) << how;
    EXPECT_EQ(msgs.at("/b")[7].log_time, 15000u);
    EXPECT_EQ(msgs.at("/b")[7].data, "{\"value\":15}");
    EXPECT_EQ(mcap_topic_to_csv(msgs.at("/b"), dir.path() / "b.csv"), 500u);
    const CsvTable t = CsvTable::read(dir.path() / "b.csv");
    EXPECT_EQ(t.cell(7, t.column("value")), "15");
    // Cut in the middle: the chunks before the cut are read.
    std::filesystem::resize_file(f, std::filesystem::file_size(f) / 2);
    const auto part = read_mcap_messages(f);
    EXPECT_GT(part.at("/a").size(), 50u) << how;
    EXPECT_LT(part.at("/a").size(), 500u) << how;
  }
  dir.write("not.mcap", "hello");
  EXPECT_THROW(read_mcap_messages(dir.path() / "not.mcap"), Error);
}

// The demo pipeline (configs/demo.toml) on a short simulated flight, recorded with
// `skyfix run --record`: every port is a topic, every message comes back in order with its
// schema, and the recording agrees packet for packet with the CSV sinks of the same run.
class RecordedDemo : public McapPeer {
 protected:
  static void SetUpTestSuite() {
    McapPeer::SetUpTestSuite();
    dir_ = new testing::TempDir("recorded_demo");
    const auto ds = dir_->path() / "ds";
    testing::ShellResult s = testing::run_shell(
        kBin + "/skyfix simulate -q " + kSrc + "/configs/sim/demo.toml --set output.path=" + ds.string() +
        " --set flight.length_m=200 --set flight.width_m=0 --set 'gnss.outages=[10, 20]' --set 'gnss.spoofs=[]'");
    ASSERT_EQ(s.code, 0) << s.output;
    const auto out = dir_->path() / "out";
    std::string sets;
    for (const char* kv : {"data.path=ds", "odometry.rig=ds/rig.toml", "map.path=ds/world.tif", "fused_log.path=out/fused.csv",
                           "fused_geojson.path=out/fused.geojson", "fused_kml.path=out/fused.kml",
                           "gnss_log.path=out/gnss.csv", "vgps_log.path=out/vgps.csv"})
      sets += std::string(" --set ") + kv;
    s = testing::run_shell("cd " + dir_->path().string() + " && " + kBin + "/skyfix run " + kSrc + "/configs/demo.toml" +
                           sets + " --record out/run.mcap 2>&1");
    log_ = new std::string(s.output);
    ASSERT_EQ(s.code, 0) << s.output;
    s = testing::run_shell("node " + kBin + "/../test-peers/mcap/read.mjs " + (out / "run.mcap").string());
    ASSERT_EQ(s.code, 0) << s.output;
    json_ = new nlohmann::json(nlohmann::json::parse(s.output));
  }
  static void TearDownTestSuite() {
    delete json_;
    delete log_;
    delete dir_;
  }
  void SetUp() override {
    McapPeer::SetUp();
    ASSERT_TRUE(json_) << (log_ ? *log_ : "");
  }
  static std::vector<const nlohmann::json*> on(const std::string& topic) {
    std::vector<const nlohmann::json*> out;
    for (const auto& m : (*json_)["messages"])
      if (m["topic"] == topic) out.push_back(&m);
    return out;
  }
  static inline testing::TempDir* dir_ = nullptr;
  static inline std::string* log_ = nullptr;
  static inline nlohmann::json* json_ = nullptr;
};

TEST_F(RecordedDemo, EveryMessageComesBackThroughTheIndexAndAsAStream) {
  const auto& j = *json_;
  const std::size_t n = j["messages"].size();
  EXPECT_GT(n, 10000u);
  EXPECT_EQ(j["statistics"]["messageCount"].get<std::size_t>(), n);
  EXPECT_EQ(j["stream"]["messages"].get<std::size_t>(), n);
  EXPECT_TRUE(j["stream"]["done"].get<bool>());
  EXPECT_GT(j["chunks"].get<int>(), 1) << "chunked, with a chunk index";
  std::int64_t last = 0;
  for (const auto& m : j["messages"]) {
    ASSERT_GE(m["logTime"].get<std::int64_t>(), last) << "in log-time order through the index";
    last = m["logTime"].get<std::int64_t>();
    ASSERT_EQ(m["logTime"], m["publishTime"]) << "both are the sensor time";
    ASSERT_EQ(m["encoding"], "json");
  }
}

TEST_F(RecordedDemo, EveryPortOfTheGraphIsATopicWithItsOwnSchema) {
  std::map<std::string, std::string> schema_of;
  for (const auto& m : (*json_)["messages"]) schema_of[m["topic"]] = m["schema"];
  const std::map<std::string, std::string> ports = {
      {"/data/image", "skyfix.Image"},         {"/data/imu", "skyfix.ImuSample"},
      {"/data/attitude", "skyfix.Attitude"},   {"/data/baro", "skyfix.BaroSample"},
      {"/data/gnss", "skyfix.GnssFix"},        {"/tracker/matches", "skyfix.Matches"},
      {"/odometry/delta", "skyfix.Displacement"}, {"/odometry/pose", "skyfix.PoseEstimate"},
      {"/vgps_frames/out", "skyfix.Image"},    {"/features/features", "skyfix.Features"},
      {"/map/fix", "skyfix.PoseEstimate"},     {"/fusion/pose", "skyfix.PoseEstimate"}};
  for (const auto& [topic, schema] : ports) EXPECT_EQ(schema_of[topic], schema) << topic;
  const std::map<std::string, std::string> views = {{"/data/image/image", "foxglove.CompressedImage"},
                                                    {"/data/gnss/fix", "foxglove.LocationFix"},
                                                    {"/map/fix/fix", "foxglove.LocationFix"},
                                                    {"/fusion/pose/fix", "foxglove.LocationFix"},
                                                    {"/fusion/pose/pose", "foxglove.PoseInFrame"},
                                                    {"/tracker/matches/annotations", "foxglove.ImageAnnotations"},
                                                    {"/features/features/annotations", "foxglove.ImageAnnotations"}};
  for (const auto& [topic, schema] : views) EXPECT_EQ(schema_of[topic], schema) << topic;
  for (const auto& s : (*json_)["schemas"]) {
    EXPECT_EQ(s["encoding"], "jsonschema");
    const auto schema = nlohmann::json::parse(s["data"].get<std::string>(), nullptr, false);
    ASSERT_FALSE(schema.is_discarded()) << s["name"];
    EXPECT_EQ(schema["title"], s["name"]);
    EXPECT_TRUE(schema["properties"].is_object()) << s["name"];
  }
}

TEST_F(RecordedDemo, TheRecordingAgreesPacketForPacketWithTheCsvSinks) {
  for (const auto& [topic, csv] : std::map<std::string, std::string>{
           {"/fusion/pose", "fused.csv"}, {"/data/gnss", "gnss.csv"}, {"/map/fix", "vgps.csv"}}) {
    const CsvTable t = CsvTable::read(dir_->path() / "out" / csv);
    const auto msgs = on(topic);
    ASSERT_EQ(msgs.size(), t.rows()) << topic;
    ASSERT_GT(t.rows(), 10u) << topic;
    const int lat = t.column("lat");
    for (std::size_t r = 0; r < t.rows(); ++r) {
      ASSERT_EQ(std::to_string((*msgs[r])["logTime"].get<std::int64_t>()), t.cell(r, 0)) << topic << " row " << r;
      const auto& data = (*msgs[r])["data"];
      if (t.number(r, lat)) {
        ASSERT_NEAR(data["lat"].get<double>(), *t.number(r, lat), 1e-9) << topic << " row " << r;
      }
    }
  }
}

TEST_F(RecordedDemo, ImagesAreJpegsAndFixesLieOnTheMap) {
  const auto images = on("/data/image/image");
  ASSERT_EQ(images.size(), on("/data/image").size());
  for (const auto* m : images) {
    ASSERT_EQ((*m)["data"]["format"], "jpeg");
    ASSERT_EQ((*m)["data"]["data"].get<std::string>().rfind("/9j/", 0), 0u) << "base64 of a JPEG's FF D8 FF";
    ASSERT_EQ((*m)["data"]["timestamp"]["sec"].get<std::int64_t>() * 1000000000 + (*m)["data"]["timestamp"]["nsec"].get<std::int64_t>(),
              (*m)["logTime"].get<std::int64_t>());
  }
  const auto fixes = on("/map/fix/fix");
  ASSERT_GT(fixes.size(), 10u);
  for (const auto* m : fixes) {
    const auto& d = (*m)["data"];
    EXPECT_NEAR(d["latitude"].get<double>(), 47.0, 0.01);  // configs/sim/demo.toml's world
    EXPECT_NEAR(d["longitude"].get<double>(), 9.0, 0.015);
    EXPECT_EQ(d["position_covariance"].size(), 9u);
  }
  std::size_t with_points = 0;
  for (const auto* m : on("/tracker/matches/annotations")) with_points += !(*m)["data"]["points"].empty();
  EXPECT_GT(with_points, on("/tracker/matches").size() / 2) << "the tracks drawn over the frames";
}

// `skyfix report --mcap` reads the recording's topics and gives the report the CSV sinks give.
TEST_F(RecordedDemo, TheFlightReportFromTheRecordingEqualsTheOneFromTheCsvSinks) {
  const std::string cd = "cd " + dir_->path().string() + " && " + kBin + "/skyfix report --dataset ds ";
  const testing::ShellResult csv = testing::run_shell(cd + "--fused out/fused.csv --gnss out/gnss.csv --vgps out/vgps.csv");
  const testing::ShellResult mcap = testing::run_shell(cd + "--mcap out/run.mcap");
  ASSERT_EQ(csv.code, 0) << csv.output;
  ASSERT_EQ(mcap.code, 0) << mcap.output;
  auto figures = [](const std::string& out) { return out.substr(0, out.find("picture:")); };
  EXPECT_EQ(figures(mcap.output), figures(csv.output));
  EXPECT_NE(mcap.output.find("visual GPS localized"), std::string::npos) << mcap.output;
  EXPECT_TRUE(std::filesystem::exists(dir_->path() / "out" / "run.report.png"));
  const testing::ShellResult wrong = testing::run_shell(cd + "--mcap out/run.mcap --fused-topic /nothing 2>&1");
  EXPECT_NE(wrong.code, 0);
  EXPECT_NE(wrong.output.find("has no topic /nothing; name the fused poses' topic with --fused-topic"), std::string::npos)
      << wrong.output;
}

// A full disk while recording: the run goes on, says so, and the file holds a valid summary of
// what it kept. The disk is "full" at 16 MB for every file (RLIMIT_FSIZE, SIGXFSZ ignored); the
// writer keeps 8 MB for the summary, and 300,000 uncompressed messages need about 27 MB.
TEST_F(McapPeer, ARunWhoseRecordingFillsTheDiskEndsTheFileCleanly) {
  testing::TempDir dir("mcap_full_run");
  dir.write("p.toml", R"(
[[node]]
name = "src"
type = "signal_source"
rate_hz = 1000
duration_s = 300
waveform = "sine"
[[node]]
name = "out"
type = "null_sink"
inputs = { in = "src" }
[[node]]
name = "record"
type = "mcap_sink"
path = "run.mcap"
compression = "none"
)");
  // bash: its ulimit -f counts KiB (dash's counts 512-byte blocks).
  const testing::ShellResult s = testing::run_shell("bash -c \"trap '' XFSZ; ulimit -f 16384; " + kBin + "/skyfix run " +
                                                    (dir.path() / "p.toml").string() + "\" 2>&1");
  EXPECT_EQ(s.code, 0) << "the pipeline's run is not lost to its recording: " << s.output;
  EXPECT_NE(s.output.find("is complete up to there"), std::string::npos) << s.output;
  const Reading r = read(dir.path() / "run.mcap");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_GT(std::stoul(r.summary.at("messages")), 50000u);
  EXPECT_LT(std::stoul(r.summary.at("messages")), 300000u);
  EXPECT_EQ(r.summary.at("read_messages"), r.summary.at("messages"));
  EXPECT_EQ(r.summary.at("stream_done"), "true");
}

// --record-ports takes the ports named, and says so of a name that matches none.
TEST_F(McapPeer, RecordPortsTakesTheNamedPortsAndWarnsOfAMisspelledOne) {
  testing::TempDir dir("mcap_ports");
  dir.write("p.toml", R"(
[[node]]
name = "a"
type = "signal_source"
duration_s = 2
[[node]]
name = "b"
type = "signal_source"
duration_s = 2
[[node]]
name = "health"
type = "health"
)");
  const std::string f = (dir.path() / "run.mcap").string();
  const testing::ShellResult s = testing::run_shell(kBin + "/skyfix run " + (dir.path() / "p.toml").string() +
                                                    " --record " + f + " --record-ports b.out,healht 2>&1");
  ASSERT_EQ(s.code, 0) << s.output;
  EXPECT_NE(s.output.find("ports entry 'healht' names no port of the graph"), std::string::npos) << s.output;
  const Reading r = read(f);
  ASSERT_EQ(r.code, 0) << r.output;
  ASSERT_EQ(r.messages.size(), 200u) << r.output;  // b only: 2 s at 100 Hz
  for (const auto& m : r.messages) EXPECT_EQ(m.at(0), "/b/out");
}

// foxglove_server in a running pipeline: @foxglove/ws-protocol's client subscribes to a topic
// and gets its messages; a client that sends garbage or drops does not stop the server, and the
// next client is served.
TEST_F(McapPeer, AFoxgloveClientSubscribesToARunningPipeline) {
  testing::TempDir dir("foxglove_live");
  int port = 0;
  {
    const testing::ShellResult p = testing::run_shell(
        "node -e \"const s=require('net').createServer().listen(0,'127.0.0.1',()=>{console.log(s.address().port);s.close()})\"");
    port = std::stoi(p.output);
  }
  dir.write("p.toml", R"(
[executor]
type = "realtime"
[[node]]
name = "src"
type = "signal_source"
rate_hz = 20
duration_s = 12
waveform = "ramp"
[[node]]
name = "out"
type = "null_sink"
inputs = { in = "src" }
[[node]]
name = "live"
type = "foxglove_server"
port = )" + std::to_string(port) + "\n");
  testing::ShellResult run;
  std::thread pipeline([&] { run = testing::run_shell(kBin + "/skyfix run " + (dir.path() / "p.toml").string() + " 2>&1"); });
  const std::string url = "ws://127.0.0.1:" + std::to_string(port);
  const std::string client = "node " + kBin + "/../test-peers/mcap/ws_client.mjs ";
  testing::ShellResult first;
  for (int attempt = 0; attempt < 50; ++attempt) {  // until the server listens
    first = testing::run_shell(client + url + " /src/out 5 2>&1");
    if (first.output.find("ECONNREFUSED") == std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const testing::ShellResult garbage = testing::run_shell(client + "--garbage " + url + " 2>&1");
  const testing::ShellResult after = testing::run_shell(client + url + " /src/out 3 2>&1");
  pipeline.join();
  EXPECT_EQ(first.code, 0) << first.output;
  EXPECT_NE(first.output.find("advertised /src/out skyfix.Scalar"), std::string::npos) << first.output;
  std::size_t messages = 0;
  double last = -1;
  for (const auto& line : split(first.output, '\n')) {
    if (line.rfind("message /src/out ", 0) != 0) continue;
    ++messages;
    const auto value = nlohmann::json::parse(line.substr(line.find('{')))["value"].get<double>();
    EXPECT_GT(value, last) << "a ramp, in order: " << line;
    last = value;
  }
  EXPECT_EQ(messages, 5u) << first.output;
  EXPECT_EQ(garbage.code, 0) << garbage.output;
  EXPECT_NE(garbage.output.find("not a JSON operation"), std::string::npos) << garbage.output;
  EXPECT_NE(garbage.output.find("subscribe: no channel 99999"), std::string::npos) << garbage.output;
  EXPECT_EQ(after.code, 0) << "served after the bad client: " << after.output;
  EXPECT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("sent an unmasked frame; disconnected"), std::string::npos) << run.output;
}

TEST_F(McapPeer, TheFoxgloveServerRefusesANonLoopbackAddressUnlessAllowed) {
  testing::TempDir dir("foxglove_remote");
  dir.write("p.toml", R"(
[[node]]
name = "src"
type = "signal_source"
[[node]]
name = "live"
type = "foxglove_server"
host = "0.0.0.0"
port = 0
)");
  const testing::ShellResult s = testing::run_shell(kBin + "/skyfix run " + (dir.path() / "p.toml").string() + " 2>&1");
  EXPECT_NE(s.code, 0);
  EXPECT_NE(s.output.find("host '0.0.0.0' is not a loopback address"), std::string::npos) << s.output;
  EXPECT_NE(s.output.find("allow_remote = true"), std::string::npos) << s.output;
}

}  // namespace
}  // namespace skyfix
