// The autopilot link against an independent MAVLink implementation: node-mavlink (from npm,
// installed by scripts/mavlink/install.sh, not vendored) plays the autopilot. It streams a
// simulated flight's IMU, attitude, barometer and GNSS over UDP loopback at their rates,
// signed, with 10,000 garbage, corrupt, cut, unsigned, forged and replayed packets among them;
// skyfix runs odometry, visual GPS and fusion on them in the realtime executor and sends the
// estimate back as GPS_INPUT and ODOMETRY, which node-mavlink decodes and checks the signatures
// of. Against the same flight replayed from its files:
//   - the fused track's ATE is within 10 % of the replay's;
//   - every GPS_INPUT has the fused position within 1e-7 deg and the fused sigmas as its
//     accuracies, every ODOMETRY the fused position in the local NED frame;
//   - each bad packet is counted under its reason, and every genuine sample is used;
//   - skyfix's packets are all signed, and node-mavlink's signature check passes on each.
// Runs serially (it paces itself on the wall clock): the replay, then the 86 s flight, about 155 s.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <regex>

#include "skyfix/estimators/evaluation/trajectory.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/mavlink_sensors.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

const std::string kBin = SKYFIX_BIN_DIR;
const std::string kSrc = SKYFIX_SOURCE_DIR;
constexpr int kPort = 24551;
constexpr int kFaults = 10000;

// The pipeline of configs/vgps_vo_fusion.toml, with its sensors from `sensors` ("data": the
// dataset's files, "ap": mavlink_source) and, with MAVLink, the estimate to mavlink_sink.
std::string pipeline(const std::filesystem::path& ds, const std::filesystem::path& out, bool mavlink,
                     const std::filesystem::path& key) {
  const std::string s = mavlink ? "ap" : "data";
  std::string c = "kind = \"pipeline\"\n[executor]\n";
  c += mavlink ? "type = \"realtime\"\nspeed = 1\nthreads = 2\n" : "type = \"replay\"\n";
  c += "[[node]]\nname = \"data\"\ntype = \"dataset\"\npath = \"" + ds.string() + "\"\ngrayscale = true\n";
  if (mavlink) {
    c += "images = true\n";
    c += "[[node]]\nname = \"ap\"\ntype = \"mavlink_source\"\nurl = \"udpin:127.0.0.1:" + std::to_string(kPort) +
         "\"\nkey_file = \"" + key.string() +
         "\"\nrequire_signing = true\nclock = \"system_time\"\nimu_hz = 200\nattitude_hz = 50\nbaro_hz = 25\n"
         "gnss_hz = 5\nground_pressure_pa = 101325\nend_after_s = 2\n";
  }
  c += "[[node]]\nname = \"tracker\"\ntype = \"klt_tracker\"\ninputs = { image = \"data.image\" }\n";
  c += "[[node]]\nname = \"odometry\"\ntype = \"homography_odometry\"\nrig = \"" + (ds / "rig.toml").string() +
       "\"\ninputs = { matches = \"tracker.matches\", attitude = \"" + s + ".attitude\", height = \"" + s +
       ".baro\", gnss = \"" + s + ".gnss\" }\n";
  c += "[[node]]\nname = \"vgps_frames\"\ntype = \"decimate\"\nevery = 5\noffset = 2\ninputs = { in = \"data.image\" }\n";
  c += "[[node]]\nname = \"features\"\ntype = \"sift\"\nn_features = 1500\ninputs = { image = \"vgps_frames.out\" }\n";
  c += "[[node]]\nname = \"map\"\ntype = \"tile_matcher\"\npath = \"" + (ds / "world.tif").string() +
       "\"\nmode = \"recovery\"\nfocal_px = 500\ntile_px = 512\nmap_sigma_m = 0\nground_alt_m = 400\n"
       "inputs = { features = \"features.features\", attitude = \"" + s + ".attitude\" }\n";
  c += "[[node]]\nname = \"fusion\"\ntype = \"fusion\"\ninputs = { odometry = \"odometry.delta\", vgps = \"map.fix\", "
       "gnss = \"" + s + ".gnss\" }\n";
  c += "[[node]]\nname = \"fused_log\"\ntype = \"csv_sink\"\npath = \"" + (out / "fused.csv").string() +
       "\"\ninputs = { in = \"fusion.pose\" }\n";
  if (mavlink)
    c += "[[node]]\nname = \"autopilot\"\ntype = \"mavlink_sink\"\nurl = \"udpin:127.0.0.1:" + std::to_string(kPort) +
         "\"\nkey_file = \"" + key.string() +
         "\"\nrequire_signing = true\ngps_input_hz = 10\nodometry_hz = 10\n"
         "inputs = { in = \"fusion.pose\", attitude = \"ap.attitude\", gnss = \"ap.gnss\" }\n";
  return c;
}

double num(const CsvTable& t, std::size_t row, const char* column) {
  const auto v = t.number(row, t.require_column(column));
  return v ? *v : NAN;
}

TrajectoryMetrics ate(const std::filesystem::path& ds, const std::filesystem::path& fused) {
  int zone = 0;
  return evaluate_trajectory(read_trajectory_csv(ds / "truth.csv", zone), read_trajectory_csv(fused, zone));
}

class MavlinkPeer : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir("mavlink_peer");
    const auto& d = dir_->path();
    testing::ShellResult s = testing::run_shell(kSrc + "/scripts/mavlink/install.sh " + kBin + "/../test-peers/mavlink");
    ASSERT_EQ(s.code, 0) << "installing node-mavlink from npm: " << s.output;
    s = testing::run_shell(kBin + "/skyfix simulate -q " + kSrc + "/configs/sim/default.toml --set output.path=" +
                           (d / "ds").string() + " --set flight.length_m=300 --set 'gnss.outages=[30, 55]'");
    ASSERT_EQ(s.code, 0) << s.output;
    dir_->write("key", "skyfix-peer-test\n");
    std::filesystem::permissions(d / "key", std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
    for (const char* run : {"replay", "live"}) {
      std::filesystem::create_directories(d / run);
      dir_->write(std::string(run) + ".toml", pipeline(d / "ds", d / run, std::string(run) == "live", d / "key"));
    }
    s = testing::run_shell(kBin + "/skyfix run " + (d / "replay.toml").string());
    ASSERT_EQ(s.code, 0) << s.output;
    // The autopilot first (it waits for skyfix), then skyfix; then the autopilot's last answers.
    const std::string peer = kBin + "/../test-peers/mavlink/autopilot.mjs";
    s = testing::run_shell("node " + peer + " --dataset " + (d / "ds").string() + " --port " + std::to_string(kPort) +
                           " --key skyfix-peer-test --faults " + std::to_string(kFaults) + " --log " +
                           (d / "back.csv").string() + " --summary " + (d / "summary.json").string() + " > " +
                           (d / "autopilot.log").string() + " 2>&1 & ap=$!; " + kBin + "/skyfix run " +
                           (d / "live.toml").string() + " --stats > " + (d / "stats.txt").string() +
                           " 2>&1; rc=$?; wait $ap; cat " + (d / "autopilot.log").string() + "; exit $rc");
    live_log_ = new std::string(s.output + testing::read_file(d / "stats.txt"));
    ASSERT_EQ(s.code, 0) << *live_log_;
  }
  static void TearDownTestSuite() {
    delete live_log_;
    delete dir_;
  }
  // A number from the autopilot's summary.json: "key": N inside the object `object`.
  static long summary(const std::string& object, const std::string& key) {
    const std::string j = testing::read_file(dir_->path() / "summary.json");
    const std::size_t o = j.find("\"" + object + "\"");
    std::smatch m;
    const std::string tail = j.substr(o == std::string::npos ? 0 : o);
    if (!std::regex_search(tail, m, std::regex("\"" + key + "\": (\\d+)"))) return -1;
    return std::stol(m[1]);
  }
  static testing::TempDir* dir_;
  static std::string* live_log_;
};
testing::TempDir* MavlinkPeer::dir_ = nullptr;
std::string* MavlinkPeer::live_log_ = nullptr;

TEST_F(MavlinkPeer, TheFusedTrackOverMavlinkIsTheReplays) {
  const auto& d = dir_->path();
  const TrajectoryMetrics replay = ate(d / "ds", d / "replay" / "fused.csv");
  const TrajectoryMetrics live = ate(d / "ds", d / "live" / "fused.csv");
  std::printf("fused ATE over MAVLink %.3f m (replay %.3f m), %d and %d poses\n", live.ate_rmse_m, replay.ate_rmse_m,
              live.samples, replay.samples);
  EXPECT_LE(live.ate_rmse_m, 1.1 * replay.ate_rmse_m) << *live_log_;
  EXPECT_GE(live.ate_rmse_m, 0.9 * replay.ate_rmse_m) << *live_log_;
  EXPECT_GE(live.samples, replay.samples * 95 / 100);
}

TEST_F(MavlinkPeer, NodeMavlinkDecodesTheFusedEstimateSignedAndExact) {
  const auto& d = dir_->path();
  const CsvTable fused = CsvTable::read(d / "live" / "fused.csv");
  const CsvTable back = CsvTable::read(d / "back.csv");
  // Fused rows by time in microseconds (GPS_INPUT and ODOMETRY carry the estimate's time).
  std::map<long long, std::size_t> by_us;
  const int c_t = fused.require_column("timestamp_ns"), c_status = fused.require_column("status");
  std::optional<mavlink::LocalNed> frame;
  for (std::size_t i = 0; i < fused.rows(); ++i) {
    by_us[std::stoll(fused.cell(i, c_t)) / 1000] = i;
    if (!frame && fused.cell(i, c_status) == "ok")
      frame.emplace(geo::LatLonAlt{num(fused, i, "lat"), num(fused, i, "lon"), num(fused, i, "alt_m")});
  }
  ASSERT_TRUE(frame);
  int gps_inputs = 0, odometry = 0, lost = 0, back_msgs = 0, origins = 0;
  for (std::size_t i = 0; i < back.rows(); ++i) {
    const std::string msg = back.cell(i, back.require_column("msg"));
    EXPECT_EQ(back.cell(i, back.require_column("signed")), "true") << "row " << i;
    EXPECT_EQ(back.cell(i, back.require_column("signature_ok")), "true") << "row " << i;
    if (msg == "SET_GPS_GLOBAL_ORIGIN") {  // ODOMETRY's frame, for an EKF without GPS
      ++origins;
      EXPECT_NEAR(num(back, i, "lat") * 1e-7, frame->origin().lat_deg, 1e-7);
      EXPECT_NEAR(num(back, i, "lon") * 1e-7, frame->origin().lon_deg, 1e-7);
      EXPECT_NEAR(num(back, i, "alt"), frame->origin().alt_m, 1e-3);
      continue;
    }
    if (msg == "STATUSTEXT") {
      const std::string text = back.cell(i, back.require_column("text"));
      lost += text.find("GNSS lost") != std::string::npos;
      back_msgs += text.find("GNSS back") != std::string::npos;
      continue;
    }
    const auto it = by_us.find(std::stoll(back.cell(i, back.require_column("time_usec"))));
    ASSERT_NE(it, by_us.end()) << msg << " at a time no fused pose has, row " << i;
    const std::size_t r = it->second;
    if (fused.cell(r, c_status) != "ok") continue;
    if (msg == "GPS_INPUT") {
      ++gps_inputs;
      EXPECT_NEAR(num(back, i, "lat") * 1e-7, num(fused, r, "lat"), 1e-7);
      EXPECT_NEAR(num(back, i, "lon") * 1e-7, num(fused, r, "lon"), 1e-7);
      const double se = num(fused, r, "std_east_m"), sn = num(fused, r, "std_north_m");
      EXPECT_NEAR(num(back, i, "horiz_accuracy"), std::hypot(se, sn), 1e-5 * (1 + std::hypot(se, sn)));
      EXPECT_NEAR(num(back, i, "vert_accuracy"), num(fused, r, "std_up_m"), 1e-5 * (1 + num(fused, r, "std_up_m")));
      EXPECT_EQ(num(back, i, "fix_type"), 3);
    } else if (msg == "ODOMETRY") {
      ++odometry;
      const Eigen::Vector3d ned = frame->ned(num(fused, r, "lat"), num(fused, r, "lon"), num(fused, r, "alt_m"));
      EXPECT_NEAR(num(back, i, "x"), ned.x(), 1e-3 * (1 + std::abs(ned.x())) * 1e-1);
      EXPECT_NEAR(num(back, i, "y"), ned.y(), 1e-3 * (1 + std::abs(ned.y())) * 1e-1);
      EXPECT_NEAR(num(back, i, "z"), ned.z(), 1e-3 * (1 + std::abs(ned.z())) * 1e-1);
      EXPECT_GE(num(back, i, "quality"), 1);
    }
  }
  std::printf("node-mavlink decoded %d GPS_INPUT and %d ODOMETRY, all signed and verified\n", gps_inputs, odometry);
  EXPECT_GE(gps_inputs, 500) << "10 Hz for the 75 s flight";
  EXPECT_GE(odometry, 500);
  EXPECT_EQ(origins, 5) << "1 Hz for the first 5 s";
  EXPECT_EQ(lost, 1) << "one GNSS outage";
  EXPECT_EQ(back_msgs, 1);
  EXPECT_EQ(summary("", "unsigned_from_skyfix"), 0);
  EXPECT_EQ(summary("", "bad_signatures_from_skyfix"), 0);
}

TEST_F(MavlinkPeer, EveryBadPacketIsCountedUnderItsReasonAndEveryGenuineSampleUsed) {
  // skyfix's --stats: "  ap   COUNT  REASON: where".
  std::map<std::string, long> skipped;
  std::smatch m;
  std::string s = *live_log_;
  const std::regex line("\\n  ap +(\\d+)  ([a-zA-Z ]+): ");
  for (auto it = std::sregex_iterator(s.begin(), s.end(), line); it != std::sregex_iterator(); ++it)
    skipped[(*it)[2]] = std::stol((*it)[1]);
  const std::map<std::string, std::string> reasons = {{"garbage", "garbage bytes"},     {"bad_crc", "bad CRC"},
                                                      {"truncated", "truncated packet"}, {"unsigned", "unsigned packet"},
                                                      {"forged", "bad signature"},      {"replayed", "replayed packet"}};
  long total = 0;
  for (const auto& [kind, reason] : reasons) {
    const long sent = summary("faults", kind);
    total += sent;
    EXPECT_EQ(skipped[reason], sent) << kind << ": " << *live_log_;
  }
  EXPECT_EQ(total, kFaults);
  // Every genuine sample the autopilot sent came out of mavlink_source: its out count.
  const long genuine = summary("sent", "HIGHRES_IMU") + summary("sent", "ATTITUDE_QUATERNION") +
                       summary("sent", "SCALED_PRESSURE") + summary("sent", "GPS_RAW_INT");
  ASSERT_TRUE(std::regex_search(s, m, std::regex("\\nap +mavlink_source +\\d+ +\\d+ +(\\d+)"))) << s;
  EXPECT_EQ(std::stol(m[1]), genuine) << s;
}

}  // namespace
}  // namespace skyfix
