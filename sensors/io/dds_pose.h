// Pose topics that ROS 2 tools can see, over Eclipse Cyclone DDS (its C API): topic
// "rt/<name>", type geometry_msgs::msg::dds_::PoseStamped_ (sensors/io/ros2/PoseStamped.idl,
// compiled by idlc), with ROS 2's default QoS (reliable, volatile, keep last 10), as
// rmw_cyclonedds_cpp does. `ros2 topic echo /leader/pose geometry_msgs/msg/PoseStamped` on the
// same domain shows what a DdsPoseWriter writes.
//
// The network is Cyclone's: set CYCLONEDDS_URI to choose interfaces (tests use loopback with
// multicast off and 127.0.0.1 as the only peer).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <optional>
#include <string>

#include "skyfix/core/base/time.h"

namespace skyfix {

struct RosPose {
  Timestamp t = 0;        // header.stamp, nanoseconds since the Unix epoch
  std::string frame_id;   // header.frame_id
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

// "rt/" + the ROS 2 topic name without its leading slash: "/leader/pose" -> "rt/leader/pose".
std::string ros2_dds_topic(const std::string& ros_topic);

class DdsPoseWriter {
 public:
  // Throws Error when the participant, topic or writer cannot be made.
  DdsPoseWriter(int domain, const std::string& ros_topic);
  ~DdsPoseWriter();
  DdsPoseWriter(const DdsPoseWriter&) = delete;
  DdsPoseWriter& operator=(const DdsPoseWriter&) = delete;
  void write(const RosPose& pose);
  int matched_readers() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class DdsPoseReader {
 public:
  DdsPoseReader(int domain, const std::string& ros_topic);
  ~DdsPoseReader();
  DdsPoseReader(const DdsPoseReader&) = delete;
  DdsPoseReader& operator=(const DdsPoseReader&) = delete;
  // The next pose, waiting up to timeout_ms; nullopt when none came.
  std::optional<RosPose> take(int timeout_ms);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skyfix
