// The output sinks, read back by the tools users point at them: gpsd (gpspipe -w) for NMEA,
// GDAL's ogrinfo for GeoJSON/KML/GPX, and a TUM parser of this test's own.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "skyfix/core/geo/geodesy.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/gpsd.h"
#include "skyfix/sensors/io/nmea.h"
#include "skyfix/test/kit/node_runner.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

constexpr Timestamp kSec = 1000000000;
constexpr Timestamp kStart = 1797000000LL * kSec;  // 2026-12-11 14:40:00 UTC, a date gpsd accepts

msg::PoseEstimate pose(int k) {
  msg::PoseEstimate p;
  p.status = msg::FixStatus::kOk;
  p.source = "test";
  p.lat_deg = 47.0 + k * 1.2345678e-5;
  p.lon_deg = 9.0 + k * 2.3456789e-5;
  p.alt_m = 500 + k;
  p.heading_deg = 45;
  p.covariance_enu = Eigen::Vector3d(1.0, 1.0, 4.0).asDiagonal();
  return p;
}

bool have(const char* tool) { return testing::run_shell(std::string("command -v ") + tool).code == 0; }

TEST(Nmea, SentencesCarryTheStandardChecksumAndFields) {
  // The NMEA 0183 example sentence's checksum.
  EXPECT_EQ(nmea_checksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"), "47");
  EXPECT_EQ(nmea_angle(48.1173, true), "4807.0380000,N");
  EXPECT_EQ(nmea_angle(-11.516666666666667, false), "01131.0000000,W");
  NmeaEncoder enc(NmeaOptions{});
  const auto s = enc.encode(kStart + kSec / 4, pose(0));
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0].substr(0, 17), "$GPGGA,144000.25,") << s[0];  // 14:40:00.25 UTC
  EXPECT_NE(s[0].find(",1,10,1.41,500.000,M,"), std::string::npos) << s[0];  // HDOP = sqrt(1 + 1)
  EXPECT_NE(s[1].find(",111226,"), std::string::npos) << s[1];  // 11 Dec 2026
  EXPECT_EQ(s[0].substr(s[0].size() - 2), "\r\n");
  msg::PoseEstimate lost;
  EXPECT_NE(enc.encode(kStart, lost)[1].find(",V,"), std::string::npos);
}

int free_port(int type) {
  const int fd = ::socket(AF_INET, type, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  ::close(fd);
  return ntohs(a.sin_port);
}

bool tcp_up(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  ::close(fd);
  return ok;
}

pid_t spawn(const std::string& cmd) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

void stop(pid_t pid) {
  ::kill(-pid, SIGTERM);
  int st = 0;
  ::waitpid(pid, &st, 0);
}

// gpsd on loopback, reading NMEA on UDP port `udp` and serving clients on `control`; its log in
// tmp/gpsd.log. Waits up to 5 s for it to listen.
pid_t start_gpsd(const testing::TempDir& tmp, int udp, int control) {
  const std::string gpsd_bin = testing::run_shell("command -v gpsd").output;
  const pid_t gpsd = spawn("exec " + gpsd_bin.substr(0, gpsd_bin.find('\n')) + " -N -n -S " + std::to_string(control) +
                           " -F " + (tmp / "gpsd.sock").string() + " udp://127.0.0.1:" + std::to_string(udp) + " > " +
                           (tmp / "gpsd.log").string() + " 2>&1");
  for (int i = 0; i < 100 && !tcp_up(control); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  return gpsd;
}

// gpsd on loopback reads the sink's UDP stream; gpspipe -w prints gpsd's TPV reports.
TEST(Nmea, GpsdReadsTheSinkAndReportsTheSamePositions) {
  if (!have("gpsd") || !have("gpspipe"))
    GTEST_SKIP() << "gpsd/gpspipe not installed (scripts/install-deps.sh installs gpsd and gpsd-clients)";
  testing::TempDir tmp("nmea_gpsd");
  const int udp = free_port(SOCK_DGRAM), control = free_port(SOCK_STREAM);
  const pid_t gpsd = start_gpsd(tmp, udp, control);
  ASSERT_TRUE(tcp_up(control)) << "gpsd did not start";
  const pid_t pipe = spawn("exec gpspipe -w 127.0.0.1:" + std::to_string(control) + " > " + (tmp / "tpv.json").string());
  std::this_thread::sleep_for(std::chrono::milliseconds(700));

  testing::NodeRunner r("type = \"nmea_sink\"\ndestination = \"udp\"\nport = " + std::to_string(udp));
  r.executor("type = \"realtime\"\nspeed = 1");
  const int n = 15;
  for (int k = 0; k < n; ++k) r.feed("in", kStart + k * kSec / 5, pose(k));
  r.run();
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  stop(pipe);
  stop(gpsd);

  std::ifstream f(tmp / "tpv.json");
  const std::regex lat_re("\"lat\":(-?[0-9.]+)"), lon_re("\"lon\":(-?[0-9.]+)");
  int tpv = 0, matched = 0;
  for (std::string line; std::getline(f, line);) {
    if (line.find("\"class\":\"TPV\"") == std::string::npos) continue;
    std::smatch a, b;
    if (!std::regex_search(line, a, lat_re) || !std::regex_search(line, b, lon_re)) continue;
    ++tpv;
    const double lat = std::stod(a[1]), lon = std::stod(b[1]);
    for (int k = 0; k < n; ++k)
      if (std::abs(lat - pose(k).lat_deg) < 1e-7 && std::abs(lon - pose(k).lon_deg) < 1e-7) {
        ++matched;
        break;
      }
  }
  std::printf("gpsd reported %d TPV positions, %d of them a sent position within 1e-7 deg\n", tpv, matched);
  EXPECT_GE(tpv, 5) << testing::run_shell("cat " + (tmp / "gpsd.log").string() + " " + (tmp / "tpv.json").string()).output;
  EXPECT_EQ(matched, tpv) << "every position gpsd reports is one the sink sent, within 1e-7 deg";
}

// skyfix -> gpsd -> skyfix: nmea_sink's stream into a real gpsd on loopback, and gpsd_source
// reading gpsd's TPV reports back as GnssFix packets, with the times and positions sent.
TEST(Gpsd, GpsdSourceReadsTheSinksFixesBackThroughGpsd) {
  if (!have("gpsd")) GTEST_SKIP() << "gpsd not installed (scripts/install-deps.sh installs it)";
  testing::TempDir tmp("gpsd_source");
  const int udp = free_port(SOCK_DGRAM), control = free_port(SOCK_STREAM);
  const pid_t gpsd = start_gpsd(tmp, udp, control);
  ASSERT_TRUE(tcp_up(control)) << "gpsd did not start";

  RunStats reader;
  std::thread read_back([&] {
    reader = testing::run_graph_text("[executor]\ntype = \"realtime\"\nspeed = 0\n[[node]]\nname = \"gps\"\n"
                                     "type = \"gpsd_source\"\nport = " + std::to_string(control) +
                                         "\nduration_s = 5\n[[node]]\nname = \"log\"\ntype = \"csv_sink\"\n"
                                         "path = \"fixes.csv\"\ninputs = { in = \"gps\" }\n",
                                     tmp.path());
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  testing::NodeRunner r("type = \"nmea_sink\"\ndestination = \"udp\"\nport = " + std::to_string(udp));
  r.executor("type = \"realtime\"\nspeed = 1");
  const int n = 15;
  for (int k = 0; k < n; ++k) r.feed("in", kStart + k * kSec / 5, pose(k));
  r.run();
  read_back.join();
  stop(gpsd);

  const CsvTable fixes = CsvTable::read(tmp / "fixes.csv");
  const int tc = fixes.require_column("timestamp_ns"), lat = fixes.require_column("lat"),
            lon = fixes.require_column("lon");
  int matched = 0;
  for (std::size_t i = 0; i < fixes.rows(); ++i)
    for (int k = 0; k < n; ++k)
      if (*fixes.integer(i, tc) == kStart + k * kSec / 5 && std::abs(*fixes.number(i, lat) - pose(k).lat_deg) < 1e-7 &&
          std::abs(*fixes.number(i, lon) - pose(k).lon_deg) < 1e-7)
        ++matched;
  std::printf("gpsd_source emitted %zu fixes, %d of them a sent fix at its time within 1e-7 deg\n", fixes.rows(), matched);
  EXPECT_GE(fixes.rows(), 5u) << testing::run_shell("cat " + (tmp / "gpsd.log").string()).output;
  EXPECT_EQ(matched, static_cast<int>(fixes.rows())) << "every fix is one the sink sent, at the time it was sent for";
}

TEST(Gpsd, TpvReportsParseAndOtherLinesDoNot) {
  const auto t = parse_gpsd_tpv(
      R"({"class":"TPV","device":"udp://127.0.0.1:1","mode":3,"time":"2026-12-11T14:40:00.200Z","ept":0.005,)"
      R"("lat":47.000012345678,"lon":9.000023456789,"altHAE":548.1,"altMSL":500.0,"epx":1.5,"epy":2.5,"epv":6.0,)"
      R"("eph":4.0,"speed":1.25,"track":45.0,"climb":0.0,"eps":[1,2],"nested":{"a":[1,{"b":"}"}]},"status":3})");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->mode, 3);
  EXPECT_EQ(t->status, 3);
  EXPECT_EQ(t->time, kStart + kSec / 5);
  EXPECT_DOUBLE_EQ(t->lat_deg, 47.000012345678);
  EXPECT_DOUBLE_EQ(t->lon_deg, 9.000023456789);
  EXPECT_DOUBLE_EQ(t->alt_hae_m, 548.1);
  EXPECT_DOUBLE_EQ(t->eph_m, 4.0);
  EXPECT_FALSE(parse_gpsd_tpv(R"({"class":"SKY","satellites":[{"PRN":1}]})"));
  EXPECT_FALSE(parse_gpsd_tpv(R"({"class":"TPV","lat":)"));
  EXPECT_FALSE(parse_gpsd_tpv("not json"));
  const auto nofix = parse_gpsd_tpv(R"({"class":"TPV","mode":1})");
  ASSERT_TRUE(nofix);
  EXPECT_TRUE(std::isnan(nofix->lat_deg));
}

// Writes `n` estimates (and one that is not ok) through a track sink.
void write_track(const std::string& type, const std::filesystem::path& file, int n) {
  testing::NodeRunner r("type = \"" + type + "\"\npath = \"" + file.string() + "\"");
  for (int k = 0; k < n; ++k) r.feed("in", kStart + k * kSec, pose(k));
  msg::PoseEstimate lost;
  r.feed("in", kStart + n * kSec, lost);
  r.run();
}

int feature_count(const std::string& ogrinfo_summary) {
  std::smatch m;
  const std::regex re("Feature Count: ([0-9]+)");
  return std::regex_search(ogrinfo_summary, m, re) ? std::stoi(m[1]) : -1;
}

TEST(TrackFiles, OgrinfoReadsGeoJsonKmlAndGpx) {
  if (!have("ogrinfo")) GTEST_SKIP() << "ogrinfo not installed (gdal-bin)";
  testing::TempDir tmp("tracks");
  const int n = 12;
  struct Case {
    const char* type;
    const char* file;
    const char* layer;
  };
  for (const Case& c : {Case{"geojson_sink", "t.geojson", ""}, Case{"kml_sink", "t.kml", "fixes"},
                        Case{"gpx_sink", "t.gpx", "track_points"}}) {
    SCOPED_TRACE(c.type);
    write_track(c.type, tmp / c.file, n);
    const auto summary = testing::run_shell("ogrinfo -ro -so -al " + (tmp / c.file).string() + " " + c.layer);
    ASSERT_EQ(summary.code, 0) << summary.output;
    EXPECT_EQ(feature_count(summary.output), n) << summary.output;
    const auto all = testing::run_shell("ogrinfo -ro -al " + (tmp / c.file).string() + " " + c.layer);
    const std::regex pt("POINT Z? ?\\(([-0-9.]+) ([-0-9.]+)");
    int points = 0;
    for (auto it = std::sregex_iterator(all.output.begin(), all.output.end(), pt); it != std::sregex_iterator(); ++it) {
      const msg::PoseEstimate p = pose(points);
      EXPECT_NEAR(std::stod((*it)[1]), p.lon_deg, 1e-8);
      EXPECT_NEAR(std::stod((*it)[2]), p.lat_deg, 1e-8);
      ++points;
    }
    EXPECT_EQ(points, n) << all.output;
  }
}

TEST(TrackFiles, TumTrajectoryIsMetresFromTheFirstPose) {
  testing::TempDir tmp("tum");
  write_track("tum_sink", tmp / "t.tum", 5);
  std::ifstream f(tmp / "t.tum");
  std::vector<std::array<double, 8>> rows;
  for (std::string line; std::getline(f, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::array<double, 8> v{};
    for (double& x : v) ASSERT_TRUE(s >> x) << line;
    rows.push_back(v);
  }
  ASSERT_EQ(rows.size(), 5u);  // the estimate that is not ok is skipped
  const geo::UtmCoord a = geo::to_utm({pose(0).lat_deg, pose(0).lon_deg});
  const geo::UtmCoord b = geo::to_utm({pose(4).lat_deg, pose(4).lon_deg}, a.zone);
  EXPECT_NEAR(rows[0][1], 0, 1e-9);
  EXPECT_NEAR(rows[4][0] - rows[0][0], 4.0, 1e-6);
  EXPECT_NEAR(rows[4][1], b.easting_m - a.easting_m, 1e-3);
  EXPECT_NEAR(rows[4][2], b.northing_m - a.northing_m, 1e-3);
  EXPECT_NEAR(rows[4][3], 4.0, 1e-3);
  EXPECT_NEAR(rows[4][7], std::cos(M_PI / 8), 1e-9);  // heading 45: ENU yaw 45, about up
}

TEST(TrackFiles, TumQuaternionIsTheHeadingWithNonNegativeW) {
  testing::TempDir tmp("tum_heading");
  const double headings[] = {0, 90, 180, 270, 300, 359};
  testing::NodeRunner r("type = \"tum_sink\"\npath = \"" + (tmp / "h.tum").string() + "\"");
  for (int k = 0; k < 6; ++k) {
    msg::PoseEstimate p = pose(k);
    p.heading_deg = headings[k];
    r.feed("in", kStart + k * kSec, p);
  }
  r.run();
  std::ifstream f(tmp / "h.tum");
  int k = 0;
  for (std::string line; std::getline(f, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::array<double, 8> v{};
    for (double& x : v) ASSERT_TRUE(s >> x) << line;
    ASSERT_LT(k, 6);
    SCOPED_TRACE(headings[k]);
    EXPECT_GE(v[7], 0);  // w
    EXPECT_NEAR(v[6] * v[6] + v[7] * v[7], 1, 1e-9);
    const double yaw = 2 * std::atan2(v[6], v[7]);  // about ENU up
    EXPECT_NEAR(geo::enu_yaw_rad_to_heading_deg(yaw), headings[k], 1e-6);
    ++k;
  }
  EXPECT_EQ(k, 6);
}

}  // namespace
}  // namespace skyfix
