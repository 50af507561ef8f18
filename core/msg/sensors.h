// Physical sensor samples: IMU, barometer, GNSS and attitude.
//
// Frames: the body frame is FRD (x forward, y right, z down); the local world frame is ENU
// (x east, y north, z up). Names carry units (_m, _rad, _deg, _mps).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

#include "skyfix/core/msg/csv_cells.h"
#include "skyfix/core/msg/foxglove.h"
#include "skyfix/core/msg/message.h"

namespace skyfix::msg {

struct ImuSample {
  Eigen::Vector3d gyro_radps = Eigen::Vector3d::Zero();  // angular rate, body frame
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();  // specific force, body frame
};

struct BaroSample {
  double altitude_m = 0;    // barometric altitude (relative to take-off unless stated by the source)
  double pressure_pa = 0;   // 0 when only altitude is known
};

struct GnssFix {
  double lat_deg = 0, lon_deg = 0;  // WGS84
  double alt_m = 0;                 // ellipsoidal height
  double h_std_m = 0, v_std_m = 0;  // 1-sigma accuracy (0 when unknown)
  int fix_type = 3;                 // 0 none, 2 2D, 3 3D, 4 RTK fixed, 5 RTK float
  int num_sats = 0;
};

// Orientation of the body: the quaternion q_world_body maps body (FRD) vectors into the ENU world frame.
struct Attitude {
  Eigen::Quaterniond q_world_body = Eigen::Quaterniond::Identity();
};

}  // namespace skyfix::msg

namespace skyfix {

template <>
struct MessageTraits<msg::ImuSample> {
  static constexpr const char* kName = "ImuSample";
  static constexpr const char* kDoc = "gyroscope (rad/s) and accelerometer (m/s^2) in the body frame";
  static msg::ImuSample interpolate(const msg::ImuSample& a, const msg::ImuSample& b, double t) {
    return {a.gyro_radps + t * (b.gyro_radps - a.gyro_radps), a.accel_mps2 + t * (b.accel_mps2 - a.accel_mps2)};
  }
  static void csv_header(std::vector<std::string>& c) { c.insert(c.end(), {"gx", "gy", "gz", "ax", "ay", "az"}); }
  static void csv_row(const msg::ImuSample& m, std::vector<std::string>& c) {
    push_cells(c, {m.gyro_radps.x(), m.gyro_radps.y(), m.gyro_radps.z(), m.accel_mps2.x(), m.accel_mps2.y(),
                   m.accel_mps2.z()});
  }
  static void serialize(const msg::ImuSample& m, WireWriter& w) {
    w.put_doubles(m.gyro_radps.data(), 3);
    w.put_doubles(m.accel_mps2.data(), 3);
  }
  static msg::ImuSample deserialize(WireReader& r) {
    msg::ImuSample m;
    r.get_doubles(m.gyro_radps.data(), 3);
    r.get_doubles(m.accel_mps2.data(), 3);
    return m;
  }
};

template <>
struct MessageTraits<msg::BaroSample> {
  static constexpr const char* kName = "BaroSample";
  static constexpr const char* kDoc = "barometric altitude (m) and pressure (Pa)";
  static msg::BaroSample interpolate(const msg::BaroSample& a, const msg::BaroSample& b, double t) {
    return {a.altitude_m + t * (b.altitude_m - a.altitude_m), a.pressure_pa + t * (b.pressure_pa - a.pressure_pa)};
  }
  static void csv_header(std::vector<std::string>& c) { c.insert(c.end(), {"altitude_m", "pressure_pa"}); }
  static void csv_row(const msg::BaroSample& m, std::vector<std::string>& c) {
    push_cells(c, {m.altitude_m, m.pressure_pa});
  }
  static void serialize(const msg::BaroSample& m, WireWriter& w) {
    w.put(m.altitude_m);
    w.put(m.pressure_pa);
  }
  static msg::BaroSample deserialize(WireReader& r) {
    msg::BaroSample m;
    m.altitude_m = r.get<double>();
    m.pressure_pa = r.get<double>();
    return m;
  }
};

template <>
struct MessageTraits<msg::GnssFix> {
  static constexpr const char* kName = "GnssFix";
  static constexpr const char* kDoc = "a WGS84 position fix with accuracy";
  // Linear in lat/lon: exact enough between fixes a fraction of a second apart.
  static msg::GnssFix interpolate(const msg::GnssFix& a, const msg::GnssFix& b, double t) {
    msg::GnssFix f = t < 0.5 ? a : b;
    f.lat_deg = a.lat_deg + t * (b.lat_deg - a.lat_deg);
    f.lon_deg = a.lon_deg + t * (b.lon_deg - a.lon_deg);
    f.alt_m = a.alt_m + t * (b.alt_m - a.alt_m);
    return f;
  }
  static void csv_header(std::vector<std::string>& c) {
    c.insert(c.end(), {"lat", "lon", "alt_m", "h_std_m", "v_std_m", "fix_type", "num_sats"});
  }
  // "fix": foxglove.LocationFix (the Map panel), when it is a fix.
  static void foxglove(const msg::GnssFix& m, Timestamp t, FoxgloveViews& v) {
    if (m.fix_type <= 0) return;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Constant(NAN);
    if (m.h_std_m > 0 && m.v_std_m > 0) {
      const double h2 = m.h_std_m * m.h_std_m / 2;  // h_std is the horizontal radius: half on each axis
      cov = Eigen::Vector3d(h2, h2, m.v_std_m * m.v_std_m).asDiagonal();
    }
    v.add("fix", "foxglove.LocationFix", foxglove_location_fix(t, "gnss", m.lat_deg, m.lon_deg, m.alt_m, cov, true));
  }
  static void csv_row(const msg::GnssFix& m, std::vector<std::string>& c) {
    push_cells(c, {m.lat_deg, m.lon_deg, m.alt_m, m.h_std_m, m.v_std_m, double(m.fix_type), double(m.num_sats)});
  }
  static void serialize(const msg::GnssFix& m, WireWriter& w) {
    const double v[] = {m.lat_deg, m.lon_deg, m.alt_m, m.h_std_m, m.v_std_m};
    w.put_doubles(v, 5);
    w.put<std::int32_t>(m.fix_type);
    w.put<std::int32_t>(m.num_sats);
  }
  static msg::GnssFix deserialize(WireReader& r) {
    msg::GnssFix m;
    double v[5];
    r.get_doubles(v, 5);
    m.lat_deg = v[0], m.lon_deg = v[1], m.alt_m = v[2], m.h_std_m = v[3], m.v_std_m = v[4];
    m.fix_type = r.get<std::int32_t>();
    m.num_sats = r.get<std::int32_t>();
    return m;
  }
};

template <>
struct MessageTraits<msg::Attitude> {
  static constexpr const char* kName = "Attitude";
  static constexpr const char* kDoc = "body orientation as a quaternion q_world_body (world ENU, body FRD)";
  static msg::Attitude interpolate(const msg::Attitude& a, const msg::Attitude& b, double t) {
    return {a.q_world_body.slerp(t, b.q_world_body)};
  }
  static void csv_header(std::vector<std::string>& c) { c.insert(c.end(), {"qw", "qx", "qy", "qz"}); }
  static void csv_row(const msg::Attitude& m, std::vector<std::string>& c) {
    const auto& q = m.q_world_body;
    push_cells(c, {q.w(), q.x(), q.y(), q.z()});
  }
  static void serialize(const msg::Attitude& m, WireWriter& w) { w.put_doubles(m.q_world_body.coeffs().data(), 4); }
  static msg::Attitude deserialize(WireReader& r) {
    msg::Attitude m;
    r.get_doubles(m.q_world_body.coeffs().data(), 4);
    return m;
  }
};

}  // namespace skyfix
