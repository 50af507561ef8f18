// Swarm nodes in isolation (NodeRunner) and the authenticated link between two graphs, with a
// man in the middle that replays, alters and garbles datagrams.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/udp.h"
#include "skyfix/sensors/sim/world.h"
#include "skyfix/test/kit/node_runner.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

constexpr Timestamp kSecond = 1'000'000'000;

msg::PoseEstimate own_pose(double east, double north) {
  msg::PoseEstimate p;
  p.status = msg::FixStatus::kOk;
  p.east_m = east, p.north_m = north, p.alt_m = 3, p.utm_zone = 32;
  p.heading_deg = 0;
  return p;
}

msg::AgentState leader_state(double east, double north, double heading_deg,
                             msg::FixStatus status = msg::FixStatus::kOk) {
  msg::AgentState s;
  s.agent_id = "leader";
  s.status = status;
  s.east_m = east, s.north_m = north, s.alt_m = 4, s.utm_zone = 32;
  s.heading_deg = heading_deg;
  s.velocity_enu = Eigen::Vector3d(1.5, 0, 0);
  return s;
}

// A leader flying east at 1.5 m/s; its link is out from 2 s to 4 s and it loses its fix at
// 5 s. The follower (line, D = 15, link_timeout_s = 1) follows, holds once the last state is
// more than 1 s old, follows again when states return, and holds while the leader is lost.
TEST(SwarmFollower, FollowsByEq3And4HoldsOnALinkTimeoutOrALostLeaderAndRecovers) {
  testing::NodeRunner r("type = \"swarm_follower\"\ndistance_m = 15\nlink_timeout_s = 1.0\naltitude_offset_m = -1");
  for (int i = 0; i <= 60; ++i) {
    const Timestamp t = i * kSecond / 10;
    const double tl = i / 10.0;
    r.feed("self", t, own_pose(1.5 * tl - 17, 0));  // 2 m behind the slot
    const bool outage = tl > 2.0 && tl < 4.0;
    if (!outage)
      r.feed("leader", t, leader_state(1.5 * tl, 0, 90, tl >= 5.0 ? msg::FixStatus::kLost : msg::FixStatus::kOk));
  }
  r.run();
  const auto& out = r.outputs("setpoint");
  ASSERT_EQ(out.size(), 61u);
  auto at = [&](double t) { return out[static_cast<std::size_t>(std::lround(t * 10))].get<msg::Setpoint>(); };
  const msg::Setpoint a = at(1.0);
  EXPECT_EQ(a.mode, "follow");
  EXPECT_NEAR(a.east_m, 1.5 - 15, 1e-9);  // eq. 3: X_L - D sin(90)
  EXPECT_NEAR(a.north_m, 0, 1e-9);
  EXPECT_NEAR(a.up_m, 3, 1e-9);  // leader 4 m, offset -1
  EXPECT_NEAR(a.along_error_m, 2, 1e-9);
  EXPECT_NEAR(a.velocity_enu.x(), 1.5 + 0.1 * 2, 1e-9);  // eq. 4
  // 2.5 s: the last state (2.0 s) is 0.5 s old: still following, the leader carried forward.
  EXPECT_EQ(at(2.5).mode, "follow");
  EXPECT_NEAR(at(2.5).east_m, 1.5 * 2.5 - 15, 1e-9);
  // 3.5 s: 1.5 s old: hold where it is, and say why.
  const msg::Setpoint h = at(3.5);
  EXPECT_EQ(h.mode, "hold");
  EXPECT_NE(h.reason.find("no leader state for 1.5 s"), std::string::npos) << h.reason;
  EXPECT_NEAR(h.east_m, 1.5 * 3.5 - 17, 1e-9);
  EXPECT_EQ(h.velocity_enu.norm(), 0);
  EXPECT_EQ(at(4.5).mode, "follow") << "states again from 4 s";
  EXPECT_EQ(at(5.5).mode, "hold");
  EXPECT_NE(at(5.5).reason.find("the leader has no fix"), std::string::npos);
}

TEST(AgentState, CarriesTheOwnPoseWithTheAgentsName) {
  testing::NodeRunner r("type = \"agent_state\"\nagent_id = \"f1\"");
  msg::PoseEstimate p = own_pose(10, 20);
  p.velocity_enu = Eigen::Vector3d(1, 2, 0);
  p.covariance_enu = Eigen::Matrix3d::Identity() * 4;
  r.feed("pose", 5, p);
  r.run();
  ASSERT_EQ(r.outputs("state").size(), 1u);
  const auto& s = r.outputs("state")[0].get<msg::AgentState>();
  EXPECT_EQ(s.agent_id, "f1");
  EXPECT_EQ(s.status, msg::FixStatus::kOk);
  EXPECT_EQ(s.east_m, 10);
  EXPECT_EQ(s.velocity_enu.y(), 2);
  EXPECT_EQ(s.covariance_enu(1, 1), 4);
}

TEST(AgentState, CrossesTheWireIntactAndABadStatusIsRefused) {
  msg::AgentState s = leader_state(306000.5, 4545000.25, 245.5);
  s.lat_deg = 41.03, s.lon_deg = -83.3;
  s.covariance_enu = Eigen::Matrix3d::Identity() * 2.25;
  const MessageType* type = message_type<msg::AgentState>();
  std::string wire;
  type->serialize(&s, wire);
  const auto back = std::static_pointer_cast<const msg::AgentState>(type->deserialize(wire.data(), wire.size()));
  EXPECT_EQ(back->agent_id, "leader");
  EXPECT_EQ(back->east_m, 306000.5);
  EXPECT_EQ(back->heading_deg, 245.5);
  EXPECT_EQ(back->velocity_enu, s.velocity_enu);
  EXPECT_EQ(back->covariance_enu, s.covariance_enu);
  EXPECT_EQ(back->lat_deg, 41.03);
  std::string bad = wire;
  bad[4 + 6] = 9;  // the status after the 6-byte id "leader" (u32 length + bytes)
  EXPECT_THROW(type->deserialize(bad.data(), bad.size()), Error);
  EXPECT_THROW(type->deserialize(wire.data(), wire.size() - 3), Error) << "truncated";
}

int free_udp_port() {
  UdpSocket probe;
  probe.bind("127.0.0.1", 0);
  return probe.port();
}

// Two graphs in one `skyfix run`: a sender signs its packets with a key file, a receiver with
// the same key writes what it accepts (the signing is the link's, whatever the message). Between them a relay forwards
// every datagram and, after the tenth, injects an old one again (replay), a copy with one bit flipped (forgery) and
// bytes that are no datagram at all. Every genuine state arrives; the three are dropped and
// counted by reason, and none reaches the receiver's output.
TEST(SwarmLink, ForgedReplayedAndGarbledDatagramsAreDroppedAndCounted) {
  testing::TempDir dir("swarm_link");
  dir.write("swarm.key", "a shared key of thirty-two bytes\n");
  ::chmod((dir / "swarm.key").c_str(), 0600);
  const int relay_port = free_udp_port(), receiver_port = free_udp_port();
  dir.write("receiver.toml", R"(
[[node]]
name = "link"
type = "udp_source"
port = )" + std::to_string(receiver_port) +
                                 R"(
message = "Scalar"
key_file = "swarm.key"
idle_timeout_s = 5
[[node]]
name = "out"
type = "csv_sink"
path = "received.csv"
inputs = { in = "link.out" }
)");
  dir.write("sender.toml", R"(
[executor]
type = "realtime"
speed = 10
[[node]]
name = "src"
type = "signal_source"
rate_hz = 20
duration_s = 3
[[node]]
name = "link"
type = "udp_sink"
port = )" + std::to_string(relay_port) +
                               R"(
key_file = "swarm.key"
inputs = { in = "src" }
)");
  UdpSocket relay_in, relay_out;
  relay_in.bind("127.0.0.1", relay_port);
  relay_out.connect("127.0.0.1", receiver_port);
  std::atomic<bool> stop{false};
  int forwarded = 0;
  std::thread relay([&] {
    std::vector<std::string> seen;
    while (!stop) {
      auto d = relay_in.receive(100);
      if (!d) continue;
      relay_out.send(*d);
      seen.push_back(*d);
      if (++forwarded == 10) {
        relay_out.send(seen[4]);  // replay
        std::string forged = seen[5];
        forged[forged.size() / 2] ^= 0x10;
        relay_out.send(forged);
        relay_out.send("SKYF garbage");
      }
    }
  });
  const testing::ShellResult run = testing::run_shell("cd " + dir.path().string() + " && " + SKYFIX_BIN_DIR +
                                                      "/skyfix run receiver.toml sender.toml");
  stop = true;
  relay.join();
  ASSERT_EQ(run.code, 0) << run.output;
  const CsvTable t = CsvTable::read(dir / "received.csv");
  ASSERT_EQ(t.rows(), 60u) << "every genuine packet, and nothing else";
  for (std::size_t r = 0; r < t.rows(); ++r)
    EXPECT_EQ(t.cell(r, 0), std::to_string(Timestamp(r) * 50000000)) << "in order, none twice";
  EXPECT_NE(run.output.find("skipped 3 records it could not use: 1 forged datagram, 1 malformed datagram, 1 replayed datagram"), std::string::npos)
      << run.output;
  EXPECT_GE(forwarded, 10);
}

}  // namespace
}  // namespace skyfix

namespace skyfix {
namespace {

// A small world and a rig for vehicle_sim: 51 m at 0.1 m, a 160 x 120 camera.
void write_world(const std::filesystem::path& dir) {
  sim::WorldOptions w;
  w.size_px = 512, w.gsd_m = 0.1, w.center_lat_deg = 47, w.center_lon_deg = 9;
  sim::generate_world(w).save_geotiff(dir / "world.tif");
  std::ofstream(dir / "rig.toml") << "[camera.down]\nmodel = \"pinhole\"\nwidth = 160\nheight = 120\nfx = 100\n"
                                     "fy = 100\ncx = 79.5\ncy = 59.5\n";
}

msg::Setpoint go_to(double east, double north, double up_m) {
  msg::Setpoint s;
  s.east_m = east, s.north_m = north, s.up_m = up_m;  // local ENU about the world's centre (utm_zone 0)
  s.velocity_enu.setZero();
  s.heading_deg = 90;
  return s;
}

}  // namespace

// vehicle_sim in isolation: the setpoints come in on its feedback port (as a back edge); it
// flies there within its limits, renders a frame at camera_rate_hz, and reports the truth in
// UTM. A hold stops it where it is.
TEST(VehicleSim, FliesTheSetpointsFedBackToItAndRendersItsSensors) {
  testing::TempDir tmp("vehicle_sim");
  write_world(tmp.path());
  testing::NodeRunner r("type = \"vehicle_sim\"\nworld = \"" + (tmp / "world.tif").string() + "\"\nrig = \"" +
                        (tmp / "rig.toml").string() +
                        "\"\nduration_s = 20\naltitude_m = 10\nstep_hz = 20\ncamera_rate_hz = 2\ngnss_rate_hz = 5\n"
                        "max_speed_mps = 2\nstart_utc = \"2026-06-01T10:00:00Z\"");
  const Timestamp epoch = 1780308000LL * kSecond;
  r.feed("setpoint", epoch + kSecond, go_to(10, 0, 400 + 12));  // ground at 400 m: 12 m up
  msg::Setpoint hold;
  hold.mode = "hold";
  r.feed("setpoint", epoch + 15 * kSecond, hold);
  r.run();
  const auto& truth = r.outputs("truth");
  ASSERT_EQ(truth.size(), 401u);  // 20 s at 20 Hz, both ends
  EXPECT_EQ(r.outputs("image").size(), 41u);
  EXPECT_EQ(r.outputs("gnss").size(), 101u);
  EXPECT_EQ(r.outputs("image")[0].get<msg::Image>().pixels.cols, 160);
  EXPECT_EQ(r.outputs("image")[0].get<msg::Image>().focal_px, 100);
  const auto& start = truth.front().get<msg::PoseEstimate>();
  const auto& at14 = truth[280].get<msg::PoseEstimate>();
  const auto& end = truth.back().get<msg::PoseEstimate>();
  EXPECT_EQ(start.utm_zone, 32);
  EXPECT_NEAR(at14.east_m - start.east_m, 10, 0.1) << "reached the setpoint's east";
  EXPECT_NEAR(at14.alt_m, 412, 0.1);
  EXPECT_NEAR(at14.heading_deg, 90, 0.5);
  EXPECT_NEAR(end.east_m, at14.east_m, 0.05) << "held where it was";
  double top = 0;
  for (const auto& p : truth) top = std::max(top, p.get<msg::PoseEstimate>().velocity_enu.head<2>().norm());
  EXPECT_LE(top, 2 + 1e-9);
  // Its barometer says the height above the ground.
  EXPECT_NEAR(r.outputs("baro").back().get<msg::BaroSample>().altitude_m, 12, 0.5);
}

// The start handshake: hold, naming who is missing, until every follower has a fix; then go.
TEST(SwarmStart, HoldsUntilEveryFollowerHasConfirmedThenGoes) {
  testing::NodeRunner r("type = \"swarm_start\"\nfollowers = [\"f1\", \"f2\"]");
  auto state = [](const char* id, msg::FixStatus st) {
    msg::AgentState s;
    s.agent_id = id, s.status = st;
    return s;
  };
  r.feed("states", 1, state("f1", msg::FixStatus::kOk));
  r.feed("states", 2, state("f2", msg::FixStatus::kLost));  // no fix yet: not confirmed
  r.feed("states", 3, state("intruder", msg::FixStatus::kOk));
  r.feed("states", 4, state("f2", msg::FixStatus::kOk));
  r.feed("states", 5, state("f1", msg::FixStatus::kOk));
  r.run();
  const auto& out = r.outputs("setpoint");
  ASSERT_EQ(out.size(), 4u);  // the stranger is ignored
  EXPECT_EQ(out[0].get<msg::Setpoint>().mode, "hold");
  EXPECT_EQ(out[0].get<msg::Setpoint>().reason, "waiting for f2 (1 of 2 confirmed)");
  EXPECT_EQ(out[1].get<msg::Setpoint>().mode, "hold");
  EXPECT_EQ(out[2].get<msg::Setpoint>().mode, "follow");
  EXPECT_EQ(out[3].get<msg::Setpoint>().mode, "follow");
}

}  // namespace skyfix
