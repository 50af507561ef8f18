#include "skyfix/sensors/io/dds_pose.h"

#include <dds/dds.h>

#include "PoseStamped.h"
#include "skyfix/core/base/diagnostics.h"

namespace skyfix {
namespace {

dds_entity_t check(dds_entity_t e, const std::string& what) {
  if (e < 0) throw Error("DDS: cannot create " + what + ": " + dds_strretcode(e));
  return e;
}

// ROS 2's default QoS: reliable, volatile, keep last 10.
dds_qos_t* ros2_qos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
  return q;
}

struct Entities {
  dds_entity_t participant = 0, topic = 0;
  Entities(int domain, const std::string& ros_topic) {
    participant = check(dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr),
                        "a participant on domain " + std::to_string(domain) + " (check CYCLONEDDS_URI)");
    topic = check(dds_create_topic(participant, &geometry_msgs_msg_dds__PoseStamped__desc,
                                   ros2_dds_topic(ros_topic).c_str(), nullptr, nullptr),
                  "topic " + ros2_dds_topic(ros_topic));
  }
  ~Entities() { dds_delete(participant); }  // deletes its children
};

}  // namespace

std::string ros2_dds_topic(const std::string& ros_topic) {
  return "rt/" + (ros_topic.rfind('/', 0) == 0 ? ros_topic.substr(1) : ros_topic);
}

struct DdsPoseWriter::Impl {
  Entities e;
  dds_entity_t writer = 0;
  Impl(int domain, const std::string& topic) : e(domain, topic) {
    dds_qos_t* q = ros2_qos();
    writer = dds_create_writer(e.participant, e.topic, q, nullptr);
    dds_delete_qos(q);
    check(writer, "a writer on " + ros2_dds_topic(topic));
  }
};

DdsPoseWriter::DdsPoseWriter(int domain, const std::string& ros_topic)
    : impl_(std::make_unique<Impl>(domain, ros_topic)) {}
DdsPoseWriter::~DdsPoseWriter() = default;

void DdsPoseWriter::write(const RosPose& p) {
  geometry_msgs_msg_dds__PoseStamped_ m{};
  m.header.stamp.sec = static_cast<int32_t>(p.t / 1'000'000'000);
  m.header.stamp.nanosec = static_cast<uint32_t>(p.t % 1'000'000'000);
  m.header.frame_id = const_cast<char*>(p.frame_id.c_str());
  m.pose.position = {p.position.x(), p.position.y(), p.position.z()};
  m.pose.orientation = {p.orientation.x(), p.orientation.y(), p.orientation.z(), p.orientation.w()};
  const dds_return_t rc = dds_write(impl_->writer, &m);
  if (rc != DDS_RETCODE_OK) throw Error(std::string("DDS: write failed: ") + dds_strretcode(rc));
}

int DdsPoseWriter::matched_readers() const {
  dds_publication_matched_status_t s{};
  dds_get_publication_matched_status(impl_->writer, &s);
  return static_cast<int>(s.current_count);
}

struct DdsPoseReader::Impl {
  Entities e;
  dds_entity_t reader = 0, waitset = 0, condition = 0;
  Impl(int domain, const std::string& topic) : e(domain, topic) {
    dds_qos_t* q = ros2_qos();
    reader = dds_create_reader(e.participant, e.topic, q, nullptr);
    dds_delete_qos(q);
    check(reader, "a reader on " + ros2_dds_topic(topic));
    waitset = check(dds_create_waitset(e.participant), "a waitset");
    condition = check(dds_create_readcondition(reader, DDS_ANY_STATE), "a read condition");
    dds_waitset_attach(waitset, condition, reader);
  }
};

DdsPoseReader::DdsPoseReader(int domain, const std::string& ros_topic)
    : impl_(std::make_unique<Impl>(domain, ros_topic)) {}
DdsPoseReader::~DdsPoseReader() = default;

std::optional<RosPose> DdsPoseReader::take(int timeout_ms) {
  for (int attempt = 0; attempt < 2; ++attempt) {
    void* samples[1] = {nullptr};
    dds_sample_info_t info[1];
    const dds_return_t n = dds_take(impl_->reader, samples, info, 1, 1);
    if (n > 0) {
      std::optional<RosPose> out;
      if (info[0].valid_data) {
        const auto* m = static_cast<const geometry_msgs_msg_dds__PoseStamped_*>(samples[0]);
        RosPose p;
        p.t = Timestamp(m->header.stamp.sec) * 1'000'000'000 + m->header.stamp.nanosec;
        p.frame_id = m->header.frame_id ? m->header.frame_id : "";
        p.position = {m->pose.position.x, m->pose.position.y, m->pose.position.z};
        p.orientation = Eigen::Quaterniond(m->pose.orientation.w, m->pose.orientation.x, m->pose.orientation.y,
                                           m->pose.orientation.z);
        out = p;
      }
      dds_return_loan(impl_->reader, samples, n);
      if (out) return out;
      continue;
    }
    if (attempt == 0) dds_waitset_wait(impl_->waitset, nullptr, 0, DDS_MSECS(timeout_ms));
  }
  return std::nullopt;
}

}  // namespace skyfix
