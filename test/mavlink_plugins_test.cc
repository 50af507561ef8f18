// mavlink_source through the NodeRunner, against a fake autopilot in a thread of the test (a
// skyfix Link on UDP loopback): its HEARTBEAT and SET_MESSAGE_INTERVAL handshake, the boot clock
// mapped to this computer's clock by TIMESYNC, the autopilot's own TIMESYNC answered, samples
// emitted in time order at the autopilot's times, and the stream's end after end_after_s.
// (The pipeline against node-mavlink, signed and with faults: test/mavlink_peer_test.cc.)
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/time.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/sensors/io/mavlink_link.h"
#include "skyfix/sensors/io/mavlink_sensors.h"
#include "skyfix/test/kit/node_runner.h"

namespace skyfix {
namespace {

using namespace mavlink;
constexpr int kPort = 24610;

// 100 ATTITUDE messages at 50 Hz from an autopilot whose boot was 100 s ago.
struct FakeAutopilot {
  std::atomic<bool> answered_timesync{false}, got_interval{false}, got_our_timesync_answer{false};
  std::vector<std::int64_t> sent_utc;  // the UTC time each ATTITUDE was stamped at
  void run() {
    LinkOptions o;
    o.url = "udpout:127.0.0.1:" + std::to_string(kPort);
    o.compid = 1;
    Link link(o);
    const std::int64_t boot0 = utc_now_ns() - 100'000'000'000LL;
    auto boot_ns = [&] { return utc_now_ns() - boot0; };
    Message hb = Message::make("HEARTBEAT");
    hb.set("type", 2), hb.set("autopilot", 12), hb.set("mavlink_version", 3);  // a quadrotor, PX4
    const auto start = std::chrono::steady_clock::now();
    int sent = 0;
    bool asked = false;
    while (std::chrono::steady_clock::now() - start < std::chrono::seconds(10) && sent < 100) {
      link.send(hb, utc_now_ns());
      if (!asked && answered_timesync) {  // the autopilot times its companion too
        link.send(timesync_request(boot_ns()), utc_now_ns());
        asked = true;
      }
      while (auto r = link.receive(10, utc_now_ns())) {
        const Message& m = r->message;
        if (m.id() == id::kTimesync && m.get_int("tc1") == 0) {
          Message a = Message::make("TIMESYNC");
          a.set_int("tc1", boot_ns());
          a.set_int("ts1", m.get_int("ts1"));
          link.send(a, utc_now_ns());
          answered_timesync = true;
        } else if (m.id() == id::kTimesync) {
          got_our_timesync_answer = true;
        } else if (m.id() == id::kCommandLong && m.get_int("command") == id::kCmdSetMessageInterval) {
          got_interval = true;
          Message ack = Message::make("COMMAND_ACK");
          ack.set("command", id::kCmdSetMessageInterval);
          link.send(ack, utc_now_ns());
        }
      }
      if (!answered_timesync) continue;
      for (int k = 0; k < 2 && sent < 100; ++k, ++sent) {  // 2 per 20 ms: 100 Hz for 1 s
        Message a = Message::make("ATTITUDE");
        const std::int64_t b = boot_ns();
        a.set("time_boot_ms", static_cast<double>(b / 1'000'000));
        a.set("yaw", 0.01 * sent);
        link.send(a, utc_now_ns());
        sent_utc.push_back(boot0 + (b / 1'000'000) * 1'000'000);
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
    for (int i = 0; i < 100; ++i) {  // keep answering until the source ends
      link.send(hb, utc_now_ns());
      while (link.receive(10, utc_now_ns())) {
      }
    }
  }
};

TEST(MavlinkSource, TimesyncMapsTheBootClockToThisComputersAndTheStreamIsInOrder) {
  FakeAutopilot ap;
  std::thread t;
  testing::NodeRunner r("type = \"mavlink_source\"\nurl = \"udpin:127.0.0.1:" + std::to_string(kPort) +
                        "\"\nclock = \"timesync\"\nend_after_s = 0.5\nwait_s = 10\n");
  r.executor("type = \"realtime\"\nspeed = 1\nclock = \"utc\"");
  t = std::thread([&] { ap.run(); });
  r.run();
  t.join();
  EXPECT_TRUE(ap.got_interval) << "rates asked with SET_MESSAGE_INTERVAL";
  EXPECT_TRUE(ap.got_our_timesync_answer) << "the autopilot's own TIMESYNC request was answered";
  const auto& att = r.outputs("attitude");
  ASSERT_EQ(att.size(), ap.sent_utc.size()) << "every sample emitted";
  for (std::size_t i = 0; i < att.size(); ++i) {
    // Off by half the TIMESYNC round trip's asymmetry: well under 1 ms on an idle loopback, a few
    // ms when the test shares the machine with others (ctest -j); the boot clock is 100 s off.
    EXPECT_NEAR(static_cast<double>(att[i].timestamp() - ap.sent_utc[i]) * 1e-6, 0, 10.0)
        << "sample " << i << ": ms off the autopilot's UTC";
    if (i > 0) {
      EXPECT_GT(att[i].timestamp(), att[i - 1].timestamp());
    }
  }
  const Eigen::Vector3d ypr = geo::ypr_deg_from_attitude(att.back().get<msg::Attitude>().q_world_body);
  EXPECT_NEAR(ypr[0], 0.01 * 99 * 180 / M_PI, 1e-3) << "the last yaw";
}

TEST(MavlinkSource, ABadUrlOrSigningWithoutAKeyIsAConfigErrorAtItsLine) {
  for (const char* body : {"url = \"udpin:127.0.0.1\"", "url = \"/dev/ttyUSB0\"", "require_signing = true"}) {
    testing::NodeRunner r(std::string("type = \"mavlink_source\"\n") + body + "\n");
    try {
      r.run();
      ADD_FAILURE() << body << " ran";
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_TRUE(what.find("HOST:PORT") != std::string::npos || what.find("baud rate") != std::string::npos ||
                  what.find("needs a key_file") != std::string::npos)
          << what;
    }
  }
}

}  // namespace
}  // namespace skyfix
