#include "skyfix/sensors/io/mavlink_sensors.h"

#include <cmath>

#include "skyfix/core/geo/frames.h"

namespace skyfix::mavlink {
namespace {

constexpr double kG = 9.80665;
constexpr double kDeg = M_PI / 180;

// The 6x6 covariance of [x y z roll pitch yaw] (NED, radians) as MAVLink's 21-element upper triangle.
void put_pose_covariance(Message& m, const char* field, const msg::PoseEstimate& p, const ExternalNavOptions& o) {
  if (!p.covariance_enu.allFinite()) {
    m.set(field, NAN, 0);  // unknown
    return;
  }
  Eigen::Matrix<double, 6, 6> c = Eigen::Matrix<double, 6, 6>::Zero();
  const Eigen::Matrix3d r = geo::rotation_enu_from_ned().transpose();  // NED <- ENU
  c.topLeftCorner<3, 3>() = r * p.covariance_enu * r.transpose();
  const double att = std::pow(o.attitude_std_deg * kDeg, 2);
  c(3, 3) = c(4, 4) = att;
  c(5, 5) = std::isfinite(p.heading_var_deg2) ? p.heading_var_deg2 * kDeg * kDeg : att;
  int k = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) m.set(field, c(i, j), k++);
}

// q_ned_body of the estimate: the attitude given, else its heading level, else nullopt.
std::optional<Eigen::Quaterniond> body_attitude(const msg::PoseEstimate& p, const std::optional<Eigen::Quaterniond>& q) {
  if (q) return q;
  if (!std::isfinite(p.heading_deg)) return std::nullopt;
  return geo::ned_attitude(geo::attitude_from_ypr_deg(p.heading_deg, 0, 0));
}

}  // namespace

int fix_type_from_gps_fix_type(int t) {
  switch (t) {
    case 2: return 2;
    case 3: case 4: case 7: case 8: return 3;  // 3D, DGPS, static, PPP
    case 5: return 5;                          // RTK float
    case 6: return 4;                          // RTK fixed
    default: return 0;
  }
}

double isa_height_m(double p_pa, double p0_pa) { return 44330.77 * (1 - std::pow(p_pa / p0_pa, 0.190263)); }
double isa_pressure_pa(double h_m, double p0_pa) { return p0_pa * std::pow(1 - h_m / 44330.77, 1 / 0.190263); }

std::optional<SampleTime> sample_time(const Message& m) {
  for (const FieldDef& f : m.def().fields) {
    if (std::string_view(f.name) == "time_boot_ms") return SampleTime{m.get_int("time_boot_ms") * 1'000'000, false};
    if (std::string_view(f.name) == "time_usec") {
      constexpr std::uint64_t kUnix2001us = 978'307'200ULL * 1'000'000ULL;
      const std::uint64_t us = m.get_uint("time_usec");
      return SampleTime{static_cast<std::int64_t>(us) * 1000, us >= kUnix2001us};
    }
  }
  return std::nullopt;
}

std::optional<msg::ImuSample> imu_from(const Message& m) {
  msg::ImuSample s;
  if (m.id() == id::kHighresImu) {
    const auto updated = m.get_int("fields_updated");
    if (updated != 0 && (updated & 0x3F) != 0x3F) return std::nullopt;  // accel and gyro not both new
    s.accel_mps2 = {m.get("xacc"), m.get("yacc"), m.get("zacc")};
    s.gyro_radps = {m.get("xgyro"), m.get("ygyro"), m.get("zgyro")};
  } else if (m.id() == id::kScaledImu || m.id() == id::kRawImu) {
    s.accel_mps2 = Eigen::Vector3d(m.get("xacc"), m.get("yacc"), m.get("zacc")) * (kG / 1000);
    s.gyro_radps = Eigen::Vector3d(m.get("xgyro"), m.get("ygyro"), m.get("zgyro")) / 1000;
  } else {
    return std::nullopt;
  }
  if (!s.accel_mps2.allFinite() || !s.gyro_radps.allFinite()) return std::nullopt;
  return s;
}

std::optional<msg::Attitude> attitude_from(const Message& m) {
  if (m.id() == id::kAttitudeQuaternion) {
    const Eigen::Vector4d q(m.get("q1"), m.get("q2"), m.get("q3"), m.get("q4"));
    if (!q.allFinite() || q.norm() < 0.5) return std::nullopt;
    return msg::Attitude{geo::attitude_from_px4(q[0], q[1], q[2], q[3])};
  }
  if (m.id() == id::kAttitude) {
    const double r = m.get("roll"), p = m.get("pitch"), y = m.get("yaw");
    if (!std::isfinite(r) || !std::isfinite(p) || !std::isfinite(y)) return std::nullopt;
    return msg::Attitude{geo::attitude_from_ypr_deg(y / kDeg, p / kDeg, r / kDeg)};
  }
  return std::nullopt;
}

msg::BaroSample baro_from(const Message& m, double p0_pa) {
  const double p = m.get("press_abs") * 100;
  return {isa_height_m(p, p0_pa), p};
}

msg::GnssFix gnss_from_gps_raw(const Message& m, bool* ellipsoidal) {
  msg::GnssFix f;
  f.lat_deg = m.get("lat") * 1e-7;
  f.lon_deg = m.get("lon") * 1e-7;
  const bool has_ellipsoid = m.get_int("alt_ellipsoid") != 0;
  f.alt_m = (has_ellipsoid ? m.get("alt_ellipsoid") : m.get("alt")) * 1e-3;
  if (ellipsoidal) *ellipsoidal = has_ellipsoid;
  f.h_std_m = m.get("h_acc") * 1e-3;  // 0: unknown
  f.v_std_m = m.get("v_acc") * 1e-3;
  f.fix_type = fix_type_from_gps_fix_type(static_cast<int>(m.get_int("fix_type")));
  const auto sats = m.get_int("satellites_visible");
  f.num_sats = sats == 255 ? 0 : static_cast<int>(sats);
  return f;
}

msg::GnssFix gnss_from_global_position(const Message& m) {
  msg::GnssFix f;
  f.lat_deg = m.get("lat") * 1e-7;
  f.lon_deg = m.get("lon") * 1e-7;
  f.alt_m = m.get("alt") * 1e-3;
  f.fix_type = 3;
  return f;
}

Message set_message_interval(std::uint8_t target_system, std::uint8_t target_component, std::uint32_t msgid,
                             double rate_hz) {
  Message m = Message::make("COMMAND_LONG");
  m.set("target_system", target_system);
  m.set("target_component", target_component);
  m.set("command", id::kCmdSetMessageInterval);
  m.set("param1", msgid);
  m.set("param2", rate_hz > 0 ? 1e6 / rate_hz : -1);  // interval in us; -1: stop it
  return m;
}

Message timesync_request(std::int64_t now_ns) {
  Message m = Message::make("TIMESYNC");
  m.set_int("tc1", 0);
  m.set_int("ts1", now_ns);
  return m;
}

Message gps_global_origin(std::uint8_t target_system, const geo::LatLonAlt& origin, double geoid_height_m) {
  Message m = Message::make("SET_GPS_GLOBAL_ORIGIN");
  m.set("target_system", target_system);
  m.set("latitude", std::round(origin.lat_deg * 1e7));
  m.set("longitude", std::round(origin.lon_deg * 1e7));
  m.set("altitude", std::round((origin.alt_m - geoid_height_m) * 1000));
  return m;
}

Message heartbeat_onboard_controller() {
  Message m = Message::make("HEARTBEAT");
  m.set("type", 18);       // MAV_TYPE_ONBOARD_CONTROLLER
  m.set("autopilot", 8);   // MAV_AUTOPILOT_INVALID: not a flight controller
  m.set("system_status", 4);  // MAV_STATE_ACTIVE
  m.set("mavlink_version", 3);
  return m;
}

Message statustext(Severity s, const std::string& text) {
  Message m = Message::make("STATUSTEXT");
  m.set("severity", static_cast<int>(s));
  m.set_text("text", text);
  return m;
}

Message gps_input_from(const msg::PoseEstimate& p, Timestamp t, const GpsInputOptions& o) {
  enum : int { kAlt = 1, kHdop = 2, kVdop = 4, kVelH = 8, kVelV = 16, kSpeedAcc = 32, kHAcc = 64, kVAcc = 128 };
  Message m = Message::make("GPS_INPUT");
  m.set_uint("time_usec", static_cast<std::uint64_t>(t / 1000));
  const GpsWeekTime gps = gps_week_time(t, o.leap_seconds);
  m.set("time_week", gps.week);
  m.set("time_week_ms", static_cast<double>(gps.ms));
  m.set("gps_id", o.gps_id);
  const bool ok = p.status == msg::FixStatus::kOk && std::isfinite(p.lat_deg) && std::isfinite(p.lon_deg);
  int ignore = kSpeedAcc;
  if (!ok) {
    m.set("fix_type", 1);  // GPS_FIX_TYPE_NO_FIX
    m.set("ignore_flags", 0xFF);
    return m;
  }
  m.set("lat", std::round(p.lat_deg * 1e7));
  m.set("lon", std::round(p.lon_deg * 1e7));
  const bool has_alt = std::isfinite(p.alt_m);
  m.set("fix_type", has_alt ? 3 : 2);
  if (has_alt) m.set("alt", p.alt_m - o.geoid_height_m);
  else ignore |= kAlt;
  const double h = horizontal_sigma_m(p), v = vertical_sigma_m(p);
  if (std::isfinite(h)) {
    m.set("horiz_accuracy", h);
    m.set("hdop", h / o.uere_m);
  } else {
    ignore |= kHAcc | kHdop;
  }
  if (std::isfinite(v) && has_alt) {
    m.set("vert_accuracy", v);
    m.set("vdop", v / o.uere_m);
  } else {
    ignore |= kVAcc | kVdop;
  }
  const Eigen::Vector3d& vel = p.velocity_enu;
  if (std::isfinite(vel.x()) && std::isfinite(vel.y())) {
    m.set("vn", vel.y());
    m.set("ve", vel.x());
  } else {
    ignore |= kVelH;
  }
  if (std::isfinite(vel.z())) m.set("vd", -vel.z());
  else ignore |= kVelV;
  m.set("ignore_flags", ignore);
  m.set("satellites_visible", o.satellites);
  if (o.gps_yaw && std::isfinite(p.heading_deg)) {
    const double cdeg = std::round(geo::wrap_360(p.heading_deg) * 100);
    m.set("yaw", cdeg == 0 ? 36000 : cdeg);  // 0 means "no yaw"; north is 36000
  }
  return m;
}

Eigen::Vector3d LocalNed::ned(double lat_deg, double lon_deg, double alt_m) const {
  const Eigen::Vector3d e = enu_.forward({lat_deg, lon_deg, std::isfinite(alt_m) ? alt_m : enu_.origin().alt_m});
  return {e.y(), e.x(), -e.z()};
}

Message odometry_from(const msg::PoseEstimate& p, Timestamp t, const LocalNed& frame,
                      const std::optional<Eigen::Quaterniond>& q_ned_body, const ExternalNavOptions& o) {
  Message m = Message::make("ODOMETRY");
  m.set_uint("time_usec", static_cast<std::uint64_t>(t / 1000));
  m.set("frame_id", o.frame_id);  // LOCAL_FRD or LOCAL_NED: axes north, east, down about the origin
  m.set("child_frame_id", 12);  // MAV_FRAME_BODY_FRD
  const Eigen::Vector3d x = frame.ned(p.lat_deg, p.lon_deg, p.alt_m);
  m.set("x", x.x());
  m.set("y", x.y());
  m.set("z", x.z());
  const auto q = body_attitude(p, q_ned_body);
  if (q) {
    m.set("q", q->w(), 0), m.set("q", q->x(), 1), m.set("q", q->y(), 2), m.set("q", q->z(), 3);
  } else {
    m.set("q", NAN, 0);
  }
  const Eigen::Vector3d& v = p.velocity_enu;
  if (v.allFinite() && q) {  // velocity in the child frame: the body
    const Eigen::Vector3d v_body = q->conjugate() * Eigen::Vector3d(v.y(), v.x(), -v.z());
    m.set("vx", v_body.x()), m.set("vy", v_body.y()), m.set("vz", v_body.z());
  } else {
    m.set("vx", NAN), m.set("vy", NAN), m.set("vz", NAN);
  }
  m.set("rollspeed", NAN), m.set("pitchspeed", NAN), m.set("yawspeed", NAN);
  put_pose_covariance(m, "pose_covariance", p, o);
  m.set("velocity_covariance", NAN, 0);
  m.set("reset_counter", o.reset_counter % 256);
  m.set("estimator_type", 3);  // MAV_ESTIMATOR_TYPE_VIO
  const double h = horizontal_sigma_m(p);
  m.set("quality", std::isfinite(h) ? std::clamp(std::round(100 / (1 + h / 5)), 1.0, 100.0) : 0);
  return m;
}

Message vision_position_from(const msg::PoseEstimate& p, Timestamp t, const LocalNed& frame,
                             const std::optional<Eigen::Quaterniond>& q_ned_body, const ExternalNavOptions& o) {
  Message m = Message::make("VISION_POSITION_ESTIMATE");
  m.set_uint("usec", static_cast<std::uint64_t>(t / 1000));
  const Eigen::Vector3d x = frame.ned(p.lat_deg, p.lon_deg, p.alt_m);
  m.set("x", x.x()), m.set("y", x.y()), m.set("z", x.z());
  if (const auto q = body_attitude(p, q_ned_body)) {
    const Eigen::Vector3d ypr = geo::ypr_deg_from_attitude(geo::attitude_from_px4(q->w(), q->x(), q->y(), q->z()));
    m.set("roll", ypr[2] * kDeg), m.set("pitch", ypr[1] * kDeg), m.set("yaw", geo::wrap_pi(ypr[0] * kDeg));
  }
  put_pose_covariance(m, "covariance", p, o);
  m.set("reset_counter", o.reset_counter % 256);
  return m;
}

}  // namespace skyfix::mavlink
