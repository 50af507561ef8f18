// dds_sink and dds_source: a swarm's poses as ROS 2 topics (rt/<agent>/pose,
// geometry_msgs/PoseStamped) over Cyclone DDS, so ROS 2 tools can see it, and back. Thin
// adapters over sensors/io/dds_pose.h.
//
// The pose: position (x, y, z) = (UTM east, UTM north, altitude) in frame_id "utm_<zone><N|S>"
// (or "enu" for local coordinates), orientation = the heading as a yaw about z (ENU: 0 east,
// counter-clockwise), header.stamp = the packet's timestamp.

#include <chrono>
#include <cmath>

#include "skyfix/core/base/log.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/sensors/io/dds_pose.h"

namespace skyfix::dds {
namespace {

std::string frame_of(int zone, bool north) {
  return zone > 0 ? "utm_" + std::to_string(zone) + (north ? "N" : "S") : "enu";
}

RosPose to_ros(Timestamp t, double east, double north, double alt, int zone, bool hemisphere_north, double heading) {
  RosPose p;
  p.t = t;
  p.frame_id = frame_of(zone, hemisphere_north);
  p.position = Eigen::Vector3d(east, north, std::isfinite(alt) ? alt : 0);
  const double yaw = std::isfinite(heading) ? geo::heading_deg_to_enu_yaw_rad(heading) : 0;
  p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  return p;
}

class DdsSink final : public Node {
 public:
  struct Options {
    std::string topic = "/leader/pose";
    int domain = 0;
    static void declare(Schema<Options>& s) {
      s.param("topic", &Options::topic).doc("the ROS 2 topic (on DDS: \"rt\" + topic), e.g. /leader/pose");
      s.param("domain", &Options::domain).range(0, 232).doc("DDS domain (ROS_DOMAIN_ID)");
    }
  };
  static constexpr const char* kType = "dds_sink";
  static void declare(ContractBuilder& c) {
    c.doc("publishes poses as a ROS 2 geometry_msgs/PoseStamped topic over Cyclone DDS")
        .description("Takes PoseEstimate or AgentState packets; rows without a position are skipped. Position "
                     "= (UTM east, north, altitude) in frame_id utm_<zone><N|S>, orientation = the heading as a "
                     "yaw about z (ENU), stamp = the packet's time. Reliable, keep last 10 (ROS 2's default). "
                     "CYCLONEDDS_URI picks the network (docs/swarm.md).")
        .input_any("in", InputPolicy::kAny, "PoseEstimate or AgentState");
  }
  DdsSink(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {}
  void open() override { writer_ = std::make_unique<DdsPoseWriter>(o_.domain, o_.topic); }
  void process(const InputSet& in, Outputs&) override {
    const Packet& p = in[0];
    if (p.is<msg::PoseEstimate>()) {
      const auto& e = p.get<msg::PoseEstimate>();
      if (e.status != msg::FixStatus::kOk || !std::isfinite(e.east_m)) return;
      writer_->write(to_ros(p.timestamp(), e.east_m, e.north_m, e.alt_m, e.utm_zone, e.north_hemisphere, e.heading_deg));
    } else if (p.is<msg::AgentState>()) {
      const auto& s = p.get<msg::AgentState>();
      if (s.status != msg::FixStatus::kOk || !std::isfinite(s.east_m)) return;
      writer_->write(to_ros(p.timestamp(), s.east_m, s.north_m, s.alt_m, s.utm_zone, s.north_hemisphere, s.heading_deg));
    } else {
      throw Error("dds_sink takes PoseEstimate or AgentState, not " + p.type_name());
    }
    ++written_;
  }
  void close(Outputs&) override { SKYFIX_LOG_INFO("{}: published {} poses on {}", name_, written_, ros2_dds_topic(o_.topic)); }

 private:
  Options o_;
  std::string name_;
  std::unique_ptr<DdsPoseWriter> writer_;
  std::uint64_t written_ = 0;
};

class DdsSource final : public Node {
 public:
  struct Options {
    std::string topic = "/leader/pose";
    int domain = 0;
    double idle_timeout_s = 10;
    double max_delay_s = 0;
    static void declare(Schema<Options>& s) {
      s.param("topic", &Options::topic).doc("the ROS 2 topic to read (geometry_msgs/PoseStamped)");
      s.param("domain", &Options::domain).range(0, 232).doc("DDS domain (ROS_DOMAIN_ID)");
      s.param("idle_timeout_s", &Options::idle_timeout_s)
          .range(0.01, 86400)
          .unit("s")
          .doc("end the stream when nothing arrives for this long");
      s.param("max_delay_s", &Options::max_delay_s)
          .range(0, 3600)
          .unit("s")
          .doc("as udp_source's: while nothing arrives, promise that nothing stamped more than this before the "
               "system clock will come (UTC stamps); 0: no promise");
    }
  };
  static constexpr const char* kType = "dds_source";
  static void declare(ContractBuilder& c) {
    c.doc("reads a ROS 2 geometry_msgs/PoseStamped topic over Cyclone DDS as PoseEstimate")
        .output<msg::PoseEstimate>("pose", "one per sample, at its header stamp (status ok, source dds)");
  }
  DdsSource(const Options& o, const NodeContext& ctx) : o_(o), ctx_(ctx) {}
  void open() override { reader_ = std::make_unique<DdsPoseReader>(o_.domain, o_.topic); }
  bool produce(Outputs& out) override {
    using Clock = std::chrono::steady_clock;
    if (last_rx_ == Clock::time_point{}) last_rx_ = Clock::now();
    while (Clock::now() - last_rx_ < std::chrono::duration<double>(o_.idle_timeout_s) && !ctx_.stop_requested()) {
      const auto p = reader_->take(50);
      if (!p) {
        if (o_.max_delay_s > 0) {
          out.promise(utc_now_ns() - seconds_to_ns(o_.max_delay_s));
          return true;
        }
        continue;
      }
      last_rx_ = Clock::now();
      if (p->t <= last_t_) continue;  // a stream's stamps increase; an older sample is late
      last_t_ = p->t;
      out.emit("pose", p->t, from_ros(*p));
      return true;
    }
    return false;
  }

 private:
  static msg::PoseEstimate from_ros(const RosPose& r) {
    msg::PoseEstimate e;
    e.status = msg::FixStatus::kOk;
    e.source = "dds";
    e.east_m = r.position.x(), e.north_m = r.position.y(), e.alt_m = r.position.z();
    int zone = 0;
    char hemi = 'N';
    if (std::sscanf(r.frame_id.c_str(), "utm_%d%c", &zone, &hemi) == 2 && zone > 0 && zone <= 60) {
      e.utm_zone = zone, e.north_hemisphere = hemi != 'S';
      const geo::LatLon ll = geo::from_utm({e.east_m, e.north_m, zone, e.north_hemisphere});
      e.lat_deg = ll.lat_deg, e.lon_deg = ll.lon_deg;
    }
    const Eigen::Vector3d x = r.orientation * Eigen::Vector3d::UnitX();
    e.heading_deg = geo::enu_yaw_rad_to_heading_deg(std::atan2(x.y(), x.x()));
    return e;
  }
  Options o_;
  NodeContext ctx_;
  std::unique_ptr<DdsPoseReader> reader_;
  std::chrono::steady_clock::time_point last_rx_{};
  Timestamp last_t_ = kTimestampMin;
};

}  // namespace
}  // namespace skyfix::dds

SKYFIX_PLUGIN(dds, "0.1.0", "MIT", "ROS 2 pose topics over Cyclone DDS: dds_sink, dds_source",
              skyfix::make_node_type<skyfix::dds::DdsSink>(), skyfix::make_node_type<skyfix::dds::DdsSource>())
