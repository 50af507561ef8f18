// The deployment binary and the GNSS-denied report on real pipelines (label accuracy: they run
// whole pipelines, so the sanitizer run leaves them out): every shipped config builds in
// skyfix-deploy, both binaries give the same fused track, and `skyfix report` says what happened.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <string>

#include "skyfix/sensors/io/csv.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

using testing::TempDir;
using Result = testing::ShellResult;
Result sh(const std::string& cmd) { return testing::run_shell(cmd); }
const std::string kSkyfix = std::string(SKYFIX_BIN_DIR) + "/skyfix";

}  // namespace

// Every shipped pipeline builds in skyfix-deploy (every node type is linked in) exactly as it
// does in skyfix, which loads the plugins from disk.
TEST(Deploy, BinaryBuildsEveryShippedConfig) {
  const std::string deploy = std::string(SKYFIX_BIN_DIR) + "/skyfix-deploy";
  const Result list = sh("find " + std::string(SKYFIX_SOURCE_DIR) + "/configs -name '*.toml' | xargs grep -l '^\\[\\[node\\]\\]' | sort");
  ASSERT_EQ(list.code, 0);
  int configs = 0, listed = 0;
  std::istringstream in(list.output);
  for (std::string file; std::getline(in, file); ++listed) {
    const Result a = sh(kSkyfix + " graph " + file + " -o /dev/null"), b = sh(deploy + " graph " + file + " -o /dev/null");
    EXPECT_EQ(b.code, a.code) << file << "\nskyfix:\n" << a.output << "\nskyfix-deploy:\n" << b.output;
    EXPECT_EQ(b.output.find("unknown node type"), std::string::npos) << file << "\n" << b.output;
    configs += a.code == 0 ? 1 : 0;
  }
  EXPECT_GE(listed, 25) << "the shipped pipelines (configs/**/*.toml with [[node]] tables)";
  EXPECT_EQ(configs, listed) << "every shipped pipeline builds";
  const Result p = sh(deploy + " plugins");
  for (const char* t : {"tile_matcher", "homography_odometry", "fusion", "nmea_sink", "video_capture", "gpsd_source", "health"})
    EXPECT_NE(p.output.find(t), std::string::npos) << t << " is linked into skyfix-deploy";
}

// The fixed binary computes what the dynamic one does: the fusion pipeline on a short flight
// gives byte-identical output (replay is deterministic).
TEST(Deploy, BinaryGivesTheSameFusedTrackAsSkyfix) {
  TempDir dir("cli_deploy_fusion");
  dir.write("sim.toml", "[world]\nsize_px = 1024\n[flight]\nplan = \"lawnmower\"\nlength_m = 150\nwidth_m = 0\n"
                        "spacing_m = 50\nstart_east_m = -75\nstart_north_m = 0\nheading_deg = 90\n[camera]\n"
                        "rate_hz = 5\n[output]\npath = \"ds\"\n");
  ASSERT_EQ(sh(kSkyfix + " simulate -q " + (dir / "sim.toml").string()).code, 0);
  const std::string ds = (dir / "ds").string(), cfg = std::string(SKYFIX_SOURCE_DIR) + "/configs/vgps_vo_fusion.toml";
  auto sets = [&](const std::string& out) {
    return " --set data.path=" + ds + " --set odometry.rig=" + ds + "/rig.toml --set map.path=" + ds +
           "/world.tif --set fused_log.path=" + out + " --set vgps_log.path=" + (dir / "v.csv").string() +
           " --set odometry_log.path=" + (dir / "o.csv").string();
  };
  const Result a = sh(kSkyfix + " run " + cfg + sets((dir / "a.csv").string()));
  ASSERT_EQ(a.code, 0) << a.output;
  const Result b = sh(std::string(SKYFIX_BIN_DIR) + "/skyfix-deploy run " + cfg + sets((dir / "b.csv").string()));
  ASSERT_EQ(b.code, 0) << b.output;
  const std::string fa = testing::read_file(dir / "a.csv"), fb = testing::read_file(dir / "b.csv");
  EXPECT_GT(CsvTable::read(dir / "a.csv").rows(), 50u);
  EXPECT_EQ(fa, fb) << "skyfix and skyfix-deploy disagree";
}

// `skyfix report` on the demo pipeline over a short flight with an outage and a 100 m spoof:
// the numbers it prints come from the files, and they say what happened.
TEST(Deploy, ReportSummarizesAGnssDeniedFlight) {
  TempDir dir("cli_report");
  dir.write("sim.toml", "[world]\nsize_px = 1024\n[flight]\nplan = \"lawnmower\"\nlength_m = 300\nwidth_m = 0\n"
                        "spacing_m = 50\nstart_east_m = -150\nstart_north_m = 0\nheading_deg = 90\n[camera]\n"
                        "rate_hz = 5\n[gnss]\noutages = [5, 12]\nspoofs = [12, 28, 100, 0]\n[output]\npath = \"ds\"\n");
  ASSERT_EQ(sh(kSkyfix + " simulate -q " + (dir / "sim.toml").string()).code, 0);
  const std::string ds = (dir / "ds").string(), out = dir.path().string();
  const Result run = sh(kSkyfix + " run " + SKYFIX_SOURCE_DIR + "/configs/demo.toml --set data.path=" + ds +
                        " --set odometry.rig=" + ds + "/rig.toml --set map.path=" + ds + "/world.tif" +
                        " --set fused_log.path=" + out + "/fused.csv --set fused_geojson.path=" + out + "/f.geojson" +
                        " --set fused_kml.path=" + out + "/f.kml --set gnss_log.path=" + out + "/gnss.csv" +
                        " --set vgps_log.path=" + out + "/vgps.csv");
  ASSERT_EQ(run.code, 0) << run.output;
  const Result r = sh(kSkyfix + " report --dataset " + ds + " --fused " + out + "/fused.csv --gnss " + out +
                      "/gnss.csv --vgps " + out + "/vgps.csv");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("GNSS lost 5-12 s; spoofed 12-28 s"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("picture: " + out + "/fused.report.png"), std::string::npos) << r.output;
  EXPECT_GT(std::filesystem::file_size(dir / "fused.report.png"), 10000u);
  const std::string json = testing::read_file(dir / "fused.report.json");
  auto number = [&](const std::string& key, std::size_t from = 0) {
    const auto at = json.find("\"" + key + "\":", from);
    EXPECT_NE(at, std::string::npos) << key << " in " << json;
    return std::stod(json.substr(at + key.size() + 3));
  };
  const auto spoof = json.find("\"gnss_spoof\"");
  EXPECT_NEAR(number("p50_m", spoof), 100, 5) << "GNSS alone is off by the spoof";
  EXPECT_LT(number("max_m", json.find("\"fused\"")), 5) << "the fused track is not";
  const auto flagged = json.find("\"gnss_flagged_s\":[[");
  ASSERT_NE(flagged, std::string::npos) << "GNSS was flagged: " << json;
  const double first = std::stod(json.substr(flagged + 19));
  EXPECT_GE(first, 12);
  EXPECT_LE(first, 17) << "flagged within seconds of the spoof's start";
  EXPECT_GT(number("vgps_frames"), 0);
}

}  // namespace skyfix
