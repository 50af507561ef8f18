// mavlink_sink: the fused estimate to the autopilot as GPS_INPUT, ODOMETRY or
// VISION_POSITION_ESTIMATE, with STATUSTEXT when GNSS is flagged, lost or back. A thin node over
// sensors/io/mavlink_link.h and mavlink_sensors.h.
#include <cmath>
#include <optional>

#include "skyfix/core/base/log.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/core/graph/node_type.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/plugins/mavlink/mavlink_nodes.h"
#include "skyfix/sensors/io/mavlink_sensors.h"

namespace skyfix::mavlink {
namespace {

class MavlinkSink final : public Node {
 public:
  struct Options : LinkNodeOptions, GpsInputOptions {
    double gps_input_hz = 5, odometry_hz = 0, vision_position_hz = 0;
    double attitude_std_deg = 2;
    std::string odometry_frame = "local_frd";
    std::vector<double> origin;
    double gnss_timeout_s = 2;
    bool statustext = true;
    bool set_origin = true;
    int target_system = 1;
    void validate(std::vector<std::string>& problems) const {
      validate_link(problems);
      if (!origin.empty() && origin.size() != 3)
        problems.push_back("origin takes [lat_deg, lon_deg, height_m], or nothing (the first ok estimate)");
      else if (origin.size() == 3 && (std::abs(origin[0]) > 90 || std::abs(origin[1]) > 180))
        problems.push_back("origin: latitude within +-90 and longitude within +-180 degrees");
    }
    static void declare(Schema<Options>& s) {
      LinkNodeOptions::declare_fields(s);
      s.param("gps_input_hz", &Options::gps_input_hz)
          .range(0, 50)
          .unit("Hz")
          .doc("GPS_INPUT at most this often (ArduPilot GPS1_TYPE = 14: skyfix as a GPS receiver); 0: none");
      s.param("odometry_hz", &Options::odometry_hz)
          .range(0, 100)
          .unit("Hz")
          .doc("ODOMETRY at most this often (ArduPilot VISO_TYPE = 1, PX4 EKF2_EV_CTRL): position in a local NED "
               "frame about the origin, attitude, body velocity, covariance, quality; 0: none");
      s.param("vision_position_hz", &Options::vision_position_hz)
          .range(0, 100)
          .unit("Hz")
          .doc("VISION_POSITION_ESTIMATE at most this often (older autopilots); 0: none");
      GpsInputOptions::declare_fields(s);
      s.param("attitude_std_deg", &Options::attitude_std_deg)
          .range(0, 90)
          .unit("deg")
          .doc("roll and pitch sigma in ODOMETRY's and VISION_POSITION_ESTIMATE's covariance (the heading's is the "
               "estimate's)");
      s.param("odometry_frame", &Options::odometry_frame)
          .choices({"local_frd", "local_ned"})
          .doc("ODOMETRY's frame_id: local_frd (MAV_FRAME_LOCAL_FRD, what ArduPilot takes) or local_ned "
               "(MAV_FRAME_LOCAL_NED, for PX4); the axes are north, east, down about the origin either way");
      s.param("origin", &Options::origin)
          .doc("origin of ODOMETRY's local NED frame: [lat_deg, lon_deg, ellipsoidal height m]; empty: the first ok "
               "estimate");
      s.param("gnss_timeout_s", &Options::gnss_timeout_s)
          .range(0.1, 60)
          .unit("s")
          .doc("with the gnss input connected: no fix for this long is \"GNSS lost\" (STATUSTEXT)");
      s.param("statustext", &Options::statustext).doc("send STATUSTEXT when GNSS is flagged, lost or back");
      s.param("set_origin", &Options::set_origin)
          .doc("with ODOMETRY or VISION_POSITION_ESTIMATE: send the local frame's origin as SET_GPS_GLOBAL_ORIGIN "
               "(once a second for the first 5 s of estimates), which ArduPilot needs to navigate on them without "
               "GPS");
      s.param("target_system", &Options::target_system).range(1, 255).doc("the autopilot's system id, for SET_GPS_GLOBAL_ORIGIN");
    }
  };
  static constexpr const char* kType = "mavlink_sink";
  static void declare(ContractBuilder& c) {
    c.doc("sends the fused estimate to an autopilot over MAVLink: GPS_INPUT, ODOMETRY, VISION_POSITION_ESTIMATE")
        .description(
            "Each selected message at most at its rate, by the estimates' times: GPS_INPUT (fix type, "
            "horizontal/vertical accuracy = the estimate's sigmas, velocity, ignore flags for what is not known, GPS "
            "week time; an estimate that is not ok sends no fix), ODOMETRY (frame LOCAL_FRD with north-east-down "
            "axes about the origin, child BODY_FRD, covariance, quality 100/(1 + sigma_h/5 m), reset_counter raised "
            "when the estimate comes back after being lost) and VISION_POSITION_ESTIMATE, with the frame's origin as "
            "SET_GPS_GLOBAL_ORIGIN. A HEARTBEAT each second "
            "as an onboard controller. STATUSTEXT when the fusion flags GNSS, and, with `gnss` connected, when "
            "GNSS is lost and back. Without a mavlink_source on the same url, use udpout:, tcp: or a serial port: "
            "an udpin link learns where to send only from what it reads. Parameters per autopilot: docs/deploy.md.")
        .input<msg::PoseEstimate>("in", InputPolicy::kAny, "the estimate (fusion.pose)")
        .input<msg::Attitude>("attitude", InputPolicy::kLatest, "the vehicle's attitude for ODOMETRY's q (else the heading, level)", true)
        .input<msg::GnssFix>("gnss", InputPolicy::kAny, "the GNSS fixes the fusion sees, for \"GNSS lost\" and \"back\"", true);
  }
  MavlinkSink(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name), bad_(ctx.bad_input) {
    nav_.attitude_std_deg = o.attitude_std_deg;
    nav_.frame_id = o.odometry_frame == "local_ned" ? 1 : 20;
    if (o.origin.size() == 3) frame_.emplace(geo::LatLonAlt{o.origin[0], o.origin[1], o.origin[2]});
  }
  void open() override {
    link_ = Link::shared(o_.link_options(), false);
    SKYFIX_LOG_INFO("{}: MAVLink to {}{}", name_, link_->describe(), link_->signing() ? ", signed" : "");
  }
  void process(const InputSet& in, Outputs&) override {
    const Timestamp t = in.timestamp();
    const std::int64_t now = utc_now_ns();
    link_->heartbeat_if_due(now);
    if (in.has(2)) {  // a fix, alone or at the same time as an estimate
      if (gnss_lost_ && o_.statustext) say(Severity::kNotice, "skyfix: GNSS back", now);
      gnss_lost_ = false;
      last_gnss_ = t;
    }
    if (!in.has(0)) return;
    const auto& p = in.get<msg::PoseEstimate>(0);
    if (p.status == msg::FixStatus::kOk && !(std::isfinite(p.lat_deg) && std::isfinite(p.lon_deg))) {
      bad_->report("non-finite position", "estimate at " + format_number(ns_to_seconds(t)) + " s (" + p.source + ")");
      return;
    }
    watch_gnss(p, t, now);
    const bool ok = p.status == msg::FixStatus::kOk;
    if (ok && !frame_) frame_.emplace(geo::LatLonAlt{p.lat_deg, p.lon_deg, std::isfinite(p.alt_m) ? p.alt_m : 0});
    if (ok) send_origin(t, now);
    if (ok && was_lost_) ++nav_.reset_counter;  // a jump: the autopilot resets its fusion of us
    was_lost_ = !ok;
    std::optional<Eigen::Quaterniond> q;
    if (in.has(1)) q = geo::ned_attitude(in.get<msg::Attitude>(1).q_world_body);
    if (due(o_.gps_input_hz, t, next_gps_)) send(gps_input_from(p, t, o_), now);
    if (!ok) return;
    if (due(o_.odometry_hz, t, next_odometry_)) send(odometry_from(p, t, *frame_, q, nav_), now);
    if (due(o_.vision_position_hz, t, next_vision_)) send(vision_position_from(p, t, *frame_, q, nav_), now);
  }
  void close(Outputs&) override {
    if (link_)
      SKYFIX_LOG_INFO("{}: {} messages sent on {}, {} not written (no peer yet, or a slow one)", name_, sent_,
                      link_->describe(), link_->send_dropped());
  }

 private:
  static bool due(double rate_hz, Timestamp t, Timestamp& next) {
    if (rate_hz <= 0 || t < next) return false;
    next = t + seconds_to_ns(1 / rate_hz) - seconds_to_ns(0.002);  // a little early: frame-time jitter
    return true;
  }
  void send(const Message& m, std::int64_t now) {
    link_->send(m, now);
    ++sent_;
  }
  // SET_GPS_GLOBAL_ORIGIN, 1 Hz for 5 s of estimate time from the first ok one (UDP may lose one).
  void send_origin(Timestamp t, std::int64_t now) {
    if (!o_.set_origin || (o_.odometry_hz <= 0 && o_.vision_position_hz <= 0)) return;
    if (origin_sent_ == 0) first_ok_ = t;
    if (origin_sent_ >= 5 || t < first_ok_ + seconds_to_ns(origin_sent_)) return;
    ++origin_sent_;
    send(gps_global_origin(static_cast<std::uint8_t>(o_.target_system), frame_->origin(), o_.geoid_height_m), now);
  }
  void say(Severity s, const std::string& text, std::int64_t now) {
    SKYFIX_LOG_INFO("{}: STATUSTEXT \"{}\"", name_, text);
    send(statustext(s, text), now);
  }
  void watch_gnss(const msg::PoseEstimate& p, Timestamp t, std::int64_t now) {
    if (!o_.statustext) return;
    const bool flagged = p.reason.rfind("GNSS flagged", 0) == 0;
    if (flagged && !flagged_) say(Severity::kWarning, "skyfix: " + p.reason.substr(0, 40), now);
    if (!flagged && flagged_) say(Severity::kNotice, "skyfix: GNSS agrees again", now);
    flagged_ = flagged;
    if (!gnss_lost_ && last_gnss_ != kTimestampMin &&  // gnss connected, and a fix heard
        t - last_gnss_ > seconds_to_ns(o_.gnss_timeout_s)) {
      gnss_lost_ = true;
      say(Severity::kWarning, "skyfix: GNSS lost, navigating on vision", now);
    }
  }

  Options o_;
  std::string name_;
  std::shared_ptr<BadInputLog> bad_;
  std::shared_ptr<Link> link_;
  ExternalNavOptions nav_;
  std::optional<LocalNed> frame_;
  Timestamp next_gps_ = kTimestampMin, next_odometry_ = kTimestampMin, next_vision_ = kTimestampMin;
  Timestamp last_gnss_ = kTimestampMin;
  bool gnss_lost_ = false, flagged_ = false, was_lost_ = false;
  int origin_sent_ = 0;
  Timestamp first_ok_ = 0;
  std::uint64_t sent_ = 0;
};

}  // namespace

NodeType mavlink_sink_type() { return make_node_type<MavlinkSink>(); }

}  // namespace skyfix::mavlink
