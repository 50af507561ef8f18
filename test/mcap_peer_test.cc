// What McapWriter (sensors/io/mcap_writer.h) writes, read back by an independent reader: the
// @mcap/core package from npm, run by node (scripts/mcap/read.mjs, installed by
// scripts/mcap/install.sh into the build tree; not vendored). Through the summary and index and
// as a stream, with every CRC checked.
#include <gtest/gtest.h>

#include <sys/resource.h>

#include <csignal>
#include <fstream>
#include <sstream>

#include "skyfix/core/base/strings.h"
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

}  // namespace
}  // namespace skyfix
