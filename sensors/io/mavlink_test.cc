// MAVLink: the message table against MAVLink's own CRC_EXTRA rule, packets byte for byte
// against node-mavlink's (an independent implementation: the golden bytes below were printed by
// node-mavlink 2.3.0), MAVLink 1 on input, truncation, resync after garbage, signing's rules,
// the boot clock's fit, and the transports on loopback and over a pseudo-terminal pair.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <pty.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <thread>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/mavlink_clock.h"
#include "skyfix/sensors/io/mavlink_frame.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/sensors/io/mavlink_link.h"
#include "skyfix/sensors/io/mavlink_sensors.h"
#include "skyfix/sensors/io/mavlink_streams.h"
#include "skyfix/sensors/io/mavlink_transport.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix::mavlink {
namespace {

std::string hex(const std::string& b) {
  static const char* d = "0123456789abcdef";
  std::string h;
  for (unsigned char c : b) h += d[c >> 4], h += d[c & 15];
  return h;
}

Message heartbeat() {
  Message hb = Message::make("HEARTBEAT");
  hb.set("type", 18);  // MAV_TYPE_ONBOARD_CONTROLLER
  hb.set("autopilot", 8);  // MAV_AUTOPILOT_INVALID
  hb.set("system_status", 4);
  hb.set("mavlink_version", 3);
  return hb;
}

std::vector<Frame> parse_all(FrameParser& p, const std::string& bytes) {
  p.feed(bytes);
  std::vector<Frame> out;
  while (auto f = p.next()) out.push_back(*f);
  return out;
}

TEST(MavlinkMessages, EveryCrcExtraFollowsFromItsFieldsAndTheWireOrderIsSortedBySize) {
  for (const MessageDef& d : message_table()) {
    EXPECT_EQ(compute_crc_extra(d), d.crc_extra) << d.name << ": a field typed, named or ordered wrongly";
    std::size_t last = 8;
    for (const FieldDef& f : d.fields) {
      if (f.extension) continue;
      EXPECT_LE(size_of(f.type), last) << d.name << "." << f.name << " is out of MAVLink's wire order";
      last = size_of(f.type);
    }
  }
  EXPECT_EQ(message_def("ODOMETRY").length, 233u);
  EXPECT_EQ(message_def("GPS_INPUT").length, 65u);
  EXPECT_EQ(message_def("HIGHRES_IMU").base_length, 62u);
}

TEST(MavlinkFrame, PacketsAreByteForByteNodeMavlinks) {
  EXPECT_EQ(hex(encode_frame(heartbeat(), {7, 1, 191})), "fd0900000701bf000000000000001208000403ed74");
  Message g = Message::make("GPS_INPUT");
  g.set_uint("time_usec", 1767225600123456ULL);
  g.set("lat", 473977420);
  g.set("lon", 85455940);
  g.set("alt", 488.25);
  g.set("horiz_accuracy", 1.5);
  g.set("vert_accuracy", 3);
  g.set("fix_type", 3);
  g.set("satellites_visible", 10);
  g.set("ignore_flags", 8 | 16 | 32);
  g.set("time_week", 2400);
  g.set("time_week_ms", 345600000);
  const std::string wire = encode_frame(g, {8, 1, 191});
  EXPECT_EQ(hex(wire),
            "fd3f00000801bfe800004022224648470600007099144c52401c44f417050020f443000000000000000000000000000000000000000000"
            "0000000000c03f000040403800600900030af745")
      << "the payload is truncated after satellites_visible: yaw is 0";
  FrameParser p;
  const auto frames = parse_all(p, wire);
  ASSERT_EQ(frames.size(), 1u);
  const Message back(*find_message(frames[0].msgid), frames[0].payload);
  EXPECT_EQ(back.get_uint("time_usec"), 1767225600123456ULL);
  EXPECT_EQ(back.get("lat"), 473977420);
  EXPECT_FLOAT_EQ(back.get("alt"), 488.25);
  EXPECT_EQ(back.get("yaw"), 0) << "zero-extended";
}

TEST(MavlinkFrame, SignedPacketsAreNodeMavlinksAndFollowTheSigningRules) {
  const SigningKey key = SigningKey::from_passphrase("skyfix-test");
  const std::int64_t t2026 = 1767225600LL * 1'000'000'000;  // 2026-01-01T00:00:00Z
  Signer s(key, 1);
  const std::string wire = encode_frame(heartbeat(), {9, 1, 191}, &s, t2026);
  EXPECT_EQ(hex(wire), "fd0901000901bf0000000000000012080004039de00100e03cd6921fbce7afcfecd5");

  FrameParser p;
  auto f = parse_all(p, wire);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_TRUE(f[0].is_signed);
  SignatureChecker c(key);
  EXPECT_FALSE(c.check(f[0], t2026 + 1'000'000'000).has_value()) << "fresh, right key";
  EXPECT_EQ(c.check(f[0], t2026), Drop::kReplayed) << "the same timestamp again on its stream";
  SignatureChecker other(SigningKey::from_passphrase("another"));
  EXPECT_EQ(other.check(f[0], t2026), Drop::kBadSignature);
  SignatureChecker later(key);
  EXPECT_EQ(later.check(f[0], t2026 + 61'000'000'000LL), Drop::kStale) << "a new stream over a minute old";
  Message hb = heartbeat();
  hb.set("system_status", 5);
  Signer wrong(SigningKey::from_passphrase("guess"), 1);
  auto g = parse_all(p, encode_frame(hb, {10, 1, 191}, &wrong, t2026 + 2'000'000'000));
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(c.check(g[0], t2026 + 2'000'000'000), Drop::kBadSignature);
  EXPECT_EQ(s.next_timestamp(t2026), signing_timestamp(t2026) + 1) << "a sender's timestamps always advance";
}

TEST(MavlinkFrame, KeyFilesHoldHexOrAPassphrase) {
  testing::TempDir dir("mavlink");
  dir.write("hex.key", std::string(62, '0') + "ff\n");
  dir.write("phrase.key", "skyfix-test\n");
  EXPECT_EQ(SigningKey::read(dir / "hex.key").bytes[31], 0xff);
  EXPECT_EQ(SigningKey::read(dir / "phrase.key").bytes, SigningKey::from_passphrase("skyfix-test").bytes);
  dir.write("empty.key", "");
  EXPECT_THROW(SigningKey::read(dir / "empty.key"), Error);
  EXPECT_THROW(SigningKey::read(dir / "missing.key"), Error);
}

TEST(MavlinkFrame, Mavlink1IsReadAndUnknownIncompatibilityFlagsAreDiscarded) {
  // A MAVLink 1 ATTITUDE, framed by hand: 0xFE, len, seq, sys, comp, id, payload, CRC.
  Message a = Message::make("ATTITUDE");
  a.set("time_boot_ms", 1234);
  a.set("yaw", 1.5);
  std::string v1;
  v1 += static_cast<char>(kMagicV1);
  v1 += static_cast<char>(28);
  v1 += std::string("\x05\x01\x01\x1e", 4);
  v1 += a.payload();
  std::uint16_t crc = crc_accumulate(a.def().crc_extra, crc16(std::string_view(v1).substr(1)));
  v1 += static_cast<char>(crc & 0xFF);
  v1 += static_cast<char>(crc >> 8);
  std::string flagged = encode_frame(a, {6, 1, 1});
  flagged[2] = 0x02;  // an incompatibility flag skyfix does not know; CRC recomputed to pass
  const std::size_t body = flagged.size() - 2;
  crc = crc_accumulate(a.def().crc_extra, crc16(std::string_view(flagged).substr(1, body - 1)));
  flagged[body] = static_cast<char>(crc & 0xFF);
  flagged[body + 1] = static_cast<char>(crc >> 8);
  FrameParser p;
  const auto f = parse_all(p, v1 + flagged);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].version, 1);
  EXPECT_FLOAT_EQ(Message(message_def("ATTITUDE"), f[0].payload).get("yaw"), 1.5);
  EXPECT_EQ(p.drops()[int(Drop::kIncompatFlags)], 1u);
}

TEST(MavlinkFrame, GarbageCorruptAndCutPacketsAreCountedAndTheGoodOnesAllCome) {
  const std::string good = encode_frame(heartbeat(), {1, 1, 191});
  std::string corrupt = good;
  corrupt[11] ^= 0x10;
  const std::string cut = good.substr(0, 8);
  std::string unknown = good;
  unknown[7] = 0x55;  // message id 0x55: not in skyfix's table
  FrameParser p;
  // Byte by byte, as a serial port delivers them. The stray marker after the noise announces
  // 253 bytes: the parser waits for them, finds the CRC wrong, and reads on from the byte after.
  std::string stream = "noise\xfd" + good + corrupt + good + cut + good + unknown + good;
  for (int i = 0; i < 15; ++i) stream += good;
  std::size_t n = 0;
  for (char c : stream) {
    p.feed(std::string(1, c));
    while (p.next()) ++n;
  }
  EXPECT_EQ(n, 4u + 15u);
  // The reason is what the bytes after a marker claim: the corrupt packet has a known id and
  // a wrong CRC; the stray marker and the cut packet read the next packet's bytes as an id
  // skyfix does not know, as does the packet of id 0x55.
  EXPECT_EQ(p.drops()[int(Drop::kBadCrc)], 1u);
  EXPECT_EQ(p.drops()[int(Drop::kUnknownMessage)], 3u);
  EXPECT_GE(p.drops()[int(Drop::kGarbage)], 1u);
  FrameParser d;
  EXPECT_EQ(parse_all(d, good + cut).size(), 1u);
  d.end_of_datagram();
  EXPECT_EQ(d.drops()[int(Drop::kTruncated)], 1u) << "a datagram that ends inside a packet";
}

TEST(MavlinkClock, FollowsADriftingBootClockAndARestart) {
  BootClock c(BootClock::Reference::kSystemTime);
  EXPECT_FALSE(c.to_utc(0));
  const std::int64_t utc0 = 1'780'000'000'000'000'000;
  const double ppm = 50;
  for (int s = 0; s <= 60; ++s) {  // SYSTEM_TIME at 1 Hz; the autopilot's crystal runs 50 ppm fast
    const std::int64_t boot_ns = s * 1'000'000'000LL;
    const std::int64_t utc = utc0 + static_cast<std::int64_t>(boot_ns / (1 + ppm * 1e-6));
    c.add_system_time(static_cast<std::uint64_t>(utc / 1000), static_cast<std::uint32_t>(boot_ns / 1'000'000));
  }
  EXPECT_NEAR(c.drift_ppm(), -ppm, 2);
  const std::int64_t boot = 70'000'000'000LL;
  const std::int64_t truth = utc0 + static_cast<std::int64_t>(boot / (1 + ppm * 1e-6));
  EXPECT_NEAR(static_cast<double>(*c.to_utc(boot) - truth) * 1e-6, 0, 0.6) << "ms, 10 s past the last sample";
  c.add_system_time(static_cast<std::uint64_t>(utc0 / 1000) + 100'000'000, 200);
  EXPECT_EQ(c.reboots(), 1);
  EXPECT_EQ(c.samples(), 1u);

  BootClock t(BootClock::Reference::kTimesync);
  t.add_timesync(5'000'000'000, utc0, utc0 + 2'000'000);  // answered in 2 ms
  EXPECT_EQ(*t.to_utc(5'000'000'000), utc0 + 1'000'000) << "read half-way through the round trip";
  t.add_system_time(1, 1);
  EXPECT_EQ(t.samples(), 1u) << "SYSTEM_TIME is not this clock's reference";
}

TEST(MavlinkTransport, UrlsInTheUsualForms) {
  EXPECT_EQ(parse_endpoint("udpin:127.0.0.1:14550").kind, Endpoint::Kind::kUdpIn);
  EXPECT_EQ(parse_endpoint("udpout:10.0.0.2:14555").port, 14555);
  EXPECT_EQ(parse_endpoint("tcp:127.0.0.1:5760").kind, Endpoint::Kind::kTcp);
  EXPECT_EQ(parse_endpoint("tcpin:0.0.0.0:5760").kind, Endpoint::Kind::kTcpIn);
  const Endpoint s = parse_endpoint("/dev/ttyACM0:921600");
  EXPECT_EQ(s.device, "/dev/ttyACM0");
  EXPECT_EQ(s.baud, 921600);
  EXPECT_EQ(parse_endpoint("serial:/dev/ttyS1:57600").device, "/dev/ttyS1");
  EXPECT_THROW(parse_endpoint("udp127.0.0.1"), Error);
  EXPECT_THROW(parse_endpoint("/dev/ttyUSB0"), Error) << "no baud rate";
  EXPECT_THROW(parse_endpoint("tcp:127.0.0.1:http"), Error);
  EXPECT_THROW(open_transport(parse_endpoint("/dev/ttyUSB0:12345")), Error) << "a baud rate termios cannot set";
}

constexpr std::int64_t kNow = 1'780'000'000'000'000'000;

TEST(MavlinkLink, UdpBothWaysWithSigningRequired) {
  testing::TempDir dir("mavlink");
  dir.write("k", "skyfix-test\n");
  std::filesystem::permissions(dir / "k", std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  // The peer needs the port in its URL: the first free one from 24550.
  std::unique_ptr<Link> server;
  int port = 0;
  for (port = 24550; port < 24600 && !server; ++port) {
    try {
      server = std::make_unique<Link>(LinkOptions{"udpin:127.0.0.1:" + std::to_string(port), dir / "k", true});
    } catch (const Error&) {
    }
  }
  ASSERT_TRUE(server);
  --port;
  Link client(LinkOptions{"udpout:127.0.0.1:" + std::to_string(port), dir / "k", true, 2, 1, 1});
  Link unsigned_client(LinkOptions{"udpout:127.0.0.1:" + std::to_string(port), {}, false, 0, 1, 1});
  unsigned_client.send(heartbeat(), kNow);
  client.send(heartbeat(), kNow);
  std::optional<Received> r;
  for (int i = 0; i < 20 && !r; ++i) r = server->receive(100, kNow);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->is_signed);
  EXPECT_EQ(server->drops()[int(Drop::kUnsigned)], 1u);
  server->send(heartbeat(), kNow);  // to the last sender
  std::optional<Received> back;
  for (int i = 0; i < 20 && !back; ++i) back = client.receive(100, kNow);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->header.compid, kCompOnboardComputer);
}

TEST(MavlinkLink, SerialOverAPseudoTerminalPair) {
  int master = -1, slave = -1;
  char name[128];
  ASSERT_EQ(openpty(&master, &slave, name, nullptr, nullptr), 0);
  LinkOptions serial;
  serial.url = std::string(name) + ":115200";
  Link link(serial);
  // The far side: an autopilot writing two packets, cut in the middle of the second.
  const std::string a = encode_frame(heartbeat(), {1, 1, 1});
  Message att = Message::make("ATTITUDE");
  att.set("roll", 0.25);
  const std::string b = encode_frame(att, {2, 1, 1});
  ASSERT_EQ(::write(master, a.data(), a.size()), static_cast<ssize_t>(a.size()));
  ASSERT_EQ(::write(master, b.data(), 5), 5);
  std::vector<Received> got;
  for (int i = 0; i < 20 && got.size() < 1; ++i)
    if (auto r = link.receive(50, kNow)) got.push_back(*r);
  ASSERT_EQ(::write(master, b.data() + 5, b.size() - 5), static_cast<ssize_t>(b.size() - 5));
  for (int i = 0; i < 20 && got.size() < 2; ++i)
    if (auto r = link.receive(50, kNow)) got.push_back(*r);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_FLOAT_EQ(got[1].message.get("roll"), 0.25);
  link.send(heartbeat(), kNow);
  char buf[64];
  std::size_t n = 0;
  for (int i = 0; i < 20 && n < a.size(); ++i) {
    const ssize_t k = ::read(master, buf + n, sizeof buf - n);
    if (k > 0) n += static_cast<std::size_t>(k);
    else std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(n, a.size()) << "skyfix's heartbeat came out of the other end";
  ::close(master);
  ::close(slave);
}

TEST(MavlinkSensors, MessagesInSkyfixsTermsAndBack) {
  EXPECT_NEAR(isa_height_m(isa_pressure_pa(123.4, 101325), 101325), 123.4, 1e-9);
  EXPECT_NEAR(isa_pressure_pa(0, 101325), 101325, 1e-9);
  Message hr = Message::make("HIGHRES_IMU");
  hr.set_uint("time_usec", 1'780'000'000'000'000ULL);
  EXPECT_TRUE(sample_time(hr)->unix_time) << "a Unix time_usec";
  EXPECT_EQ(sample_time(hr)->ns, 1'780'000'000'000'000'000LL);
  hr.set_uint("time_usec", 12'000'000);
  EXPECT_FALSE(sample_time(hr)->unix_time) << "12 s since boot";
  EXPECT_NEAR(isa_height_m(89875, 101325), 1000, 1) << "the standard atmosphere at 1 km: 898.75 hPa";
  // An attitude written as MAVLink's NED quaternion comes back as it was.
  const Eigen::Quaterniond q = geo::attitude_from_ypr_deg(30, 5, -3);
  const Eigen::Quaterniond ned = geo::ned_attitude(q);
  Message aq = Message::make("ATTITUDE_QUATERNION");
  aq.set("q1", ned.w()), aq.set("q2", ned.x()), aq.set("q3", ned.y()), aq.set("q4", ned.z());
  EXPECT_LT(attitude_from(aq)->q_world_body.angularDistance(q), 1e-6);
  Message e = Message::make("ATTITUDE");
  e.set("yaw", 30 * M_PI / 180), e.set("pitch", 5 * M_PI / 180), e.set("roll", -3 * M_PI / 180);
  EXPECT_LT(attitude_from(e)->q_world_body.angularDistance(q), 1e-6);
  Message imu = Message::make("SCALED_IMU");
  imu.set("zacc", -1000), imu.set("xgyro", 100);
  EXPECT_NEAR(imu_from(imu)->accel_mps2.z(), -9.80665, 1e-9) << "mG";
  EXPECT_NEAR(imu_from(imu)->gyro_radps.x(), 0.1, 1e-12) << "mrad/s";
  Message gps = Message::make("GPS_RAW_INT");
  gps.set("lat", 470000001), gps.set("alt", 400000), gps.set("alt_ellipsoid", 448000), gps.set("h_acc", 1500);
  gps.set("fix_type", 6);
  bool ellipsoidal = false;
  const msg::GnssFix f = gnss_from_gps_raw(gps, &ellipsoidal);
  EXPECT_TRUE(ellipsoidal);
  EXPECT_DOUBLE_EQ(f.alt_m, 448.0);
  EXPECT_DOUBLE_EQ(f.h_std_m, 1.5);
  EXPECT_EQ(f.fix_type, 4) << "RTK fixed";

  msg::PoseEstimate p;
  p.status = msg::FixStatus::kOk;
  p.lat_deg = 47.0001, p.lon_deg = 9.0, p.alt_m = 500;
  p.covariance_enu = Eigen::Vector3d(4, 9, 16).asDiagonal();
  p.velocity_enu = {1, 2, -0.5};
  p.heading_deg = 90;
  const Timestamp t = utc_ns(2026, 6, 1, 10);
  const Message g = gps_input_from(p, t, {});
  EXPECT_EQ(g.get("lat"), 470001000);
  EXPECT_FLOAT_EQ(g.get("horiz_accuracy"), std::sqrt(13.0));
  EXPECT_FLOAT_EQ(g.get("vert_accuracy"), 4);
  EXPECT_FLOAT_EQ(g.get("vn"), 2);
  EXPECT_FLOAT_EQ(g.get("vd"), 0.5);
  EXPECT_EQ(g.get_int("ignore_flags"), 32) << "only the speed accuracy is unknown";
  EXPECT_EQ(g.get_int("time_week"), gps_week_time(t).week);
  p.status = msg::FixStatus::kLost;
  EXPECT_EQ(gps_input_from(p, t, {}).get_int("fix_type"), 1) << "no fix";
  p.status = msg::FixStatus::kOk;
  // ODOMETRY: 0.0001 deg north of the origin is 11.1 m north.
  const LocalNed frame({47.0, 9.0, 500});
  const Message o = odometry_from(p, t, frame, std::nullopt, {});
  EXPECT_NEAR(o.get("x"), 11.12, 0.01);
  EXPECT_NEAR(o.get("y"), 0, 1e-3);
  EXPECT_NEAR(o.get("pose_covariance", 0), 9, 1e-5) << "north variance first";
  EXPECT_NEAR(o.get("pose_covariance", 6), 4, 1e-5) << "then east (index 6 of the upper triangle)";
  EXPECT_NEAR(o.get("q", 0), std::cos(M_PI / 4), 1e-6) << "heading 90: yaw about down";
  EXPECT_NEAR(o.get("vx"), 1, 1e-5) << "body forward = east at heading 90";
  EXPECT_EQ(o.get_int("quality"), std::lround(100 / (1 + std::sqrt(13.0) / 5)));
}

TEST(MavlinkStreams, ARefusedStreamFallsBackAndTheFirstHeardIsKept) {
  StreamPlan plan;
  plan.add("imu", {105, 26, 27}, 50);
  const auto t0 = StreamPlan::Clock::now();
  auto r = plan.due(t0, 1, 1);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].get("param1"), 105);
  EXPECT_EQ(r[0].get("param2"), 20000) << "interval in us";
  Message nack = Message::make("COMMAND_ACK");
  nack.set("command", 511), nack.set("result", 3);
  plan.on_ack(nack);
  r = plan.due(t0, 1, 1);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].get("param1"), 26) << "SCALED_IMU next";
  EXPECT_EQ(plan.accept(27), 0) << "RAW_IMU came first: it is the stream's";
  EXPECT_EQ(plan.accept(105), -1) << "another candidate is then ignored";
  EXPECT_EQ(plan.accept(30), -1) << "not a stream's message";
}

}  // namespace
}  // namespace skyfix::mavlink
