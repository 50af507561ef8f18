// ROS 2 pose topics over Cyclone DDS, on loopback with multicast off: a reader of the test's
// own, written with the Cyclone DDS C API and the ROS 2 type, receives the poses a graph's
// dds_sink publishes on rt/leader/pose; dds_source reads a PoseStamped topic back.
#include <gtest/gtest.h>

#include <dds/dds.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <thread>
#include <vector>

#include "PoseStamped.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/sensors/io/dds_pose.h"
#include "skyfix/test/kit/node_runner.h"

namespace skyfix {
namespace {

constexpr Timestamp kSecond = 1'000'000'000;
constexpr int kDomain = 77;  // away from ROS 2's default 0

// Loopback only, no multicast, this machine as the only peer: no packet leaves it.
void loopback_only() {
  setenv("CYCLONEDDS_URI",
         "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface address=\"127.0.0.1\"/>"
         "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto"
         "</ParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>",
         1);
}

msg::AgentState state(double east, double north, double heading) {
  msg::AgentState s;
  s.agent_id = "leader", s.status = msg::FixStatus::kOk;
  s.east_m = east, s.north_m = north, s.alt_m = 404, s.utm_zone = 32;
  s.heading_deg = heading;
  return s;
}

}  // namespace

TEST(Dds, AReaderWithTheCApiAndTheRos2TypeReceivesTheLeadersPoses) {
  loopback_only();
  // The test's own reader: plain Cyclone DDS C API, the ROS 2 type compiled from IDL.
  const dds_entity_t participant = dds_create_participant(kDomain, nullptr, nullptr);
  ASSERT_GT(participant, 0) << dds_strretcode(participant);
  const dds_entity_t topic =
      dds_create_topic(participant, &geometry_msgs_msg_dds__PoseStamped__desc, "rt/leader/pose", nullptr, nullptr);
  ASSERT_GT(topic, 0);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  const dds_entity_t reader = dds_create_reader(participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  ASSERT_GT(reader, 0);

  testing::NodeRunner r("type = \"dds_sink\"\ntopic = \"/leader/pose\"\ndomain = " + std::to_string(kDomain));
  for (int i = 0; i < 20; ++i) r.feed("in", 1'797'000'000 * kSecond + i * kSecond / 5, state(500000 + i, 5205000, 90));
  msg::AgentState lost = state(0, 0, 0);
  lost.status = msg::FixStatus::kLost;
  r.feed("in", 1'797'000'000 * kSecond + 20 * kSecond / 5, lost);  // no position: not published
  r.run();

  std::vector<geometry_msgs_msg_dds__PoseStamped_> got;
  for (int tries = 0; tries < 100 && got.size() < 20; ++tries) {
    void* samples[8] = {nullptr};
    dds_sample_info_t info[8];
    const int n = dds_take(reader, samples, info, 8, 8);
    for (int k = 0; k < n; ++k)
      if (info[k].valid_data) {
        auto m = *static_cast<geometry_msgs_msg_dds__PoseStamped_*>(samples[k]);
        m.header.frame_id = nullptr;  // owned by the loan
        got.push_back(m);
        if (got.size() == 1) {
          EXPECT_STREQ(static_cast<geometry_msgs_msg_dds__PoseStamped_*>(samples[k])->header.frame_id, "utm_32N");
        }
      }
    if (n > 0) dds_return_loan(reader, samples, n);
    if (got.size() < 20) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  dds_delete(participant);
  ASSERT_EQ(got.size(), 20u);
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(got[i].header.stamp.sec, 1'797'000'000 + i / 5);
    EXPECT_EQ(got[i].header.stamp.nanosec, static_cast<uint32_t>((i % 5) * 200'000'000));
    EXPECT_DOUBLE_EQ(got[i].pose.position.x, 500000 + i);
    EXPECT_DOUBLE_EQ(got[i].pose.position.y, 5205000);
    EXPECT_DOUBLE_EQ(got[i].pose.position.z, 404);
    // Heading 90 (east) is ENU yaw 0: the identity.
    EXPECT_NEAR(got[i].pose.orientation.w, 1, 1e-12);
  }
}

TEST(Dds, DdsSourceReadsAPoseStampedTopicAsPoseEstimates) {
  loopback_only();
  DdsPoseWriter writer(kDomain, "/f1/pose");
  std::atomic<bool> done{false};
  std::thread t([&] {
    // Volatile, as ROS 2's default: write once the node's reader has matched.
    for (int k = 0; k < 500 && writer.matched_readers() == 0; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    for (int i = 0; i < 10; ++i) {
      RosPose p;
      p.t = (1'797'000'000 + i) * kSecond;
      p.frame_id = "utm_32N";
      p.position = Eigen::Vector3d(500000, 5205000 + i, 403);
      p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));  // north
      writer.write(p);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    done = true;
  });
  testing::NodeRunner r("type = \"dds_source\"\ntopic = \"/f1/pose\"\nidle_timeout_s = 1.5\ndomain = " +
                        std::to_string(kDomain));
  r.run();
  t.join();
  const auto& out = r.outputs("pose");
  ASSERT_EQ(out.size(), 10u);
  const auto& last = out.back().get<msg::PoseEstimate>();
  EXPECT_EQ(out.back().timestamp(), (1'797'000'000 + 9) * kSecond);
  EXPECT_EQ(last.utm_zone, 32);
  EXPECT_DOUBLE_EQ(last.north_m, 5205009);
  EXPECT_NEAR(last.heading_deg, 0, 1e-9);
  EXPECT_NEAR(last.lat_deg, 47.0, 0.01);
}

}  // namespace skyfix
