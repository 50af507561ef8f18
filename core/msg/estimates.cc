#include "skyfix/core/msg/estimates.h"

#include <cmath>
#include <string>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

const char* msg::to_string(FixStatus s) {
  switch (s) {
    case FixStatus::kOk: return "ok";
    case FixStatus::kRejected: return "rejected";
    case FixStatus::kLost: return "lost";
  }
  return "unknown";
}

namespace {
msg::FixStatus status_from_wire(std::int32_t v) {
  if (v < 0 || v > 2) throw Error("fix status " + std::to_string(v) + " on the wire is none of ok, rejected, lost");
  return static_cast<msg::FixStatus>(v);
}
}  // namespace

void MessageTraits<msg::PoseEstimate>::csv_row(const msg::PoseEstimate& m, std::vector<std::string>& c) {
  c.push_back(m.image);
  c.push_back(msg::to_string(m.status));
  const bool ok = m.status == msg::FixStatus::kOk;
  const double nan = std::nan("");
  push_cells(c, {ok ? m.lat_deg : nan, ok ? m.lon_deg : nan, ok ? m.alt_m : nan, ok ? m.east_m : nan,
                 ok ? m.north_m : nan, double(m.utm_zone), ok ? m.heading_deg : nan, double(m.inliers),
                 std::sqrt(m.covariance_enu(0, 0)), std::sqrt(m.covariance_enu(1, 1)),
                 ok ? std::sqrt(m.covariance_enu(2, 2)) : nan, ok ? m.velocity_enu.x() : nan,
                 ok ? m.velocity_enu.y() : nan, ok ? m.velocity_enu.z() : nan, ok ? m.pitch_deg : nan,
                 ok ? m.roll_deg : nan, ok ? m.agl_m : nan, ok ? m.ground_alt_m : nan, ok ? m.ground_sigma_m : nan});
  c.push_back(m.ground_source);
  c.push_back(m.source);
  c.push_back(m.reason);
}

void MessageTraits<msg::PoseEstimate>::foxglove(const msg::PoseEstimate& m, Timestamp t, FoxgloveViews& v) {
  if (m.status != msg::FixStatus::kOk) return;
  const std::string frame = m.source.empty() ? "skyfix" : m.source;
  if (std::isfinite(m.lat_deg) && std::isfinite(m.lon_deg))
    v.add("fix", "foxglove.LocationFix", foxglove_location_fix(t, frame, m.lat_deg, m.lon_deg, m.alt_m, m.covariance_enu));
  if (std::isfinite(m.east_m) && std::isfinite(m.north_m)) {
    const std::string world = m.utm_zone == 0 ? std::string("enu")
                                              : "utm" + std::to_string(m.utm_zone) + (m.north_hemisphere ? "n" : "s");
    v.add("pose", "foxglove.PoseInFrame",
          foxglove_pose_in_frame(t, world, {m.east_m, m.north_m, m.alt_m},
                                 enu_orientation(m.heading_deg, m.pitch_deg, m.roll_deg)));
  }
}

void MessageTraits<msg::PoseEstimate>::serialize(const msg::PoseEstimate& m, WireWriter& w) {
  w.put<std::int32_t>(static_cast<std::int32_t>(m.status));
  w.put_string(m.reason);
  w.put_string(m.source);
  w.put_string(m.image);
  const double v[] = {m.lat_deg,     m.lon_deg,          m.alt_m,     m.east_m,  m.north_m,
                      m.heading_deg, m.heading_var_deg2, m.pitch_deg, m.roll_deg};
  w.put_doubles(v, 9);
  w.put<std::int32_t>(m.utm_zone);
  w.put<std::uint8_t>(m.north_hemisphere ? 1 : 0);
  w.put<std::int32_t>(m.inliers);
  w.put_doubles(m.covariance_enu.data(), 9);
  w.put_doubles(m.velocity_enu.data(), 3);
  const double g[] = {m.agl_m, m.ground_alt_m, m.ground_sigma_m};
  w.put_doubles(g, 3);
  w.put_string(m.ground_source);
}

msg::PoseEstimate MessageTraits<msg::PoseEstimate>::deserialize(WireReader& r) {
  msg::PoseEstimate m;
  m.status = status_from_wire(r.get<std::int32_t>());
  m.reason = r.get_string();
  m.source = r.get_string();
  m.image = r.get_string();
  double v[9];
  r.get_doubles(v, 9);
  m.lat_deg = v[0], m.lon_deg = v[1], m.alt_m = v[2], m.east_m = v[3], m.north_m = v[4], m.heading_deg = v[5],
  m.heading_var_deg2 = v[6], m.pitch_deg = v[7], m.roll_deg = v[8];
  m.utm_zone = r.get<std::int32_t>();
  m.north_hemisphere = r.get<std::uint8_t>() != 0;
  m.inliers = r.get<std::int32_t>();
  r.get_doubles(m.covariance_enu.data(), 9);
  r.get_doubles(m.velocity_enu.data(), 3);
  double g[3];
  r.get_doubles(g, 3);
  m.agl_m = g[0], m.ground_alt_m = g[1], m.ground_sigma_m = g[2];
  m.ground_source = r.get_string();
  return m;
}


void MessageTraits<msg::AgentState>::csv_row(const msg::AgentState& m, std::vector<std::string>& c) {
  c.push_back(m.agent_id);
  c.push_back(msg::to_string(m.status));
  push_cells(c, {m.lat_deg, m.lon_deg, m.alt_m, m.east_m, m.north_m, double(m.utm_zone), m.heading_deg,
                 m.velocity_enu.x(), m.velocity_enu.y(), m.velocity_enu.z(), std::sqrt(m.covariance_enu(0, 0)),
                 std::sqrt(m.covariance_enu(1, 1)), std::sqrt(m.covariance_enu(2, 2))});
}

void MessageTraits<msg::AgentState>::serialize(const msg::AgentState& m, WireWriter& w) {
  w.put_string(m.agent_id);
  w.put<std::int32_t>(static_cast<std::int32_t>(m.status));
  const double v[] = {m.lat_deg, m.lon_deg, m.alt_m, m.east_m, m.north_m, m.heading_deg};
  w.put_doubles(v, 6);
  w.put<std::int32_t>(m.utm_zone);
  w.put<std::uint8_t>(m.north_hemisphere ? 1 : 0);
  w.put_doubles(m.velocity_enu.data(), 3);
  w.put_doubles(m.covariance_enu.data(), 9);
}

msg::AgentState MessageTraits<msg::AgentState>::deserialize(WireReader& r) {
  msg::AgentState m;
  m.agent_id = r.get_string();
  m.status = status_from_wire(r.get<std::int32_t>());
  double v[6];
  r.get_doubles(v, 6);
  m.lat_deg = v[0], m.lon_deg = v[1], m.alt_m = v[2], m.east_m = v[3], m.north_m = v[4], m.heading_deg = v[5];
  m.utm_zone = r.get<std::int32_t>();
  m.north_hemisphere = r.get<std::uint8_t>() != 0;
  r.get_doubles(m.velocity_enu.data(), 3);
  r.get_doubles(m.covariance_enu.data(), 9);
  return m;
}

void MessageTraits<msg::Setpoint>::csv_row(const msg::Setpoint& m, std::vector<std::string>& c) {
  c.push_back(m.mode);
  push_cells(c, {m.east_m, m.north_m, m.up_m, double(m.utm_zone), m.velocity_enu.x(), m.velocity_enu.y(),
                 m.velocity_enu.z(), m.heading_deg, m.separation_m, m.along_error_m});
  c.push_back(m.reason);
}

void MessageTraits<msg::Setpoint>::serialize(const msg::Setpoint& m, WireWriter& w) {
  w.put_string(m.mode);
  w.put_string(m.reason);
  const double v[] = {m.east_m, m.north_m, m.up_m, m.heading_deg, m.separation_m, m.along_error_m};
  w.put_doubles(v, 6);
  w.put<std::int32_t>(m.utm_zone);
  w.put<std::uint8_t>(m.north_hemisphere ? 1 : 0);
  w.put_doubles(m.velocity_enu.data(), 3);
}

msg::Setpoint MessageTraits<msg::Setpoint>::deserialize(WireReader& r) {
  msg::Setpoint m;
  m.mode = r.get_string();
  m.reason = r.get_string();
  double v[6];
  r.get_doubles(v, 6);
  m.east_m = v[0], m.north_m = v[1], m.up_m = v[2], m.heading_deg = v[3], m.separation_m = v[4],
  m.along_error_m = v[5];
  m.utm_zone = r.get<std::int32_t>();
  m.north_hemisphere = r.get<std::uint8_t>() != 0;
  r.get_doubles(m.velocity_enu.data(), 3);
  return m;
}

}  // namespace skyfix
