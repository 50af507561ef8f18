// Estimates: poses, detections, tracks and the swarm's agent states and setpoints.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "skyfix/core/msg/csv_cells.h"
#include "skyfix/core/msg/foxglove.h"
#include "skyfix/core/msg/message.h"

namespace skyfix::msg {

enum class FixStatus { kOk = 0, kRejected = 1, kLost = 2 };
const char* to_string(FixStatus s);

// A position (and heading) estimate with its uncertainty and provenance.
struct PoseEstimate {
  FixStatus status = FixStatus::kLost;
  std::string reason;            // why rejected or lost; empty when ok
  std::string source;            // which estimator produced it ("tile_matcher", "fusion", ...)
  std::string image;             // the frame it belongs to, when there is one
  double lat_deg = NAN, lon_deg = NAN, alt_m = NAN;  // WGS84, alt ellipsoidal; NaN when unknown
  double east_m = NAN, north_m = NAN;                // UTM (or local ENU, see `frame`)
  // The ground under the reported point, where the estimator knows it: its height above
  // ground (agl_m, measured: visual GPS from the scale or the 3D pose), and the ground's own
  // ellipsoidal height with its 1-sigma (from a DEM, reference views, or a stated height;
  // ground_sigma_m infinite when the ground was assumed, not known). alt_m = ground_alt_m +
  // agl_m then; the fusion learns the ground where it is not known (docs/fusion.md).
  double agl_m = NAN, ground_alt_m = NAN, ground_sigma_m = NAN;
  std::string ground_source;  // "dem", "views" (the map's ground) or "stated" (a configured height); "" none
  int utm_zone = 0;                                  // 0: east/north are local ENU
  bool north_hemisphere = true;
  double heading_deg = NAN;      // compass heading, clockwise from north
  // The vehicle's pitch and roll (aerospace, degrees) seen by a downward camera (image up =
  // forward), when the estimator measures them (tile_matcher: from the homography); else NaN.
  double pitch_deg = NAN, roll_deg = NAN;
  int inliers = 0;
  Eigen::Matrix3d covariance_enu = Eigen::Matrix3d::Constant(NAN);  // m^2, east/north/up
  double heading_var_deg2 = NAN;
  Eigen::Vector3d velocity_enu = Eigen::Vector3d::Constant(NAN);  // m/s, east/north/up; NaN when not estimated
};

// An estimate's 1-sigma horizontal radius, sqrt(var_e + var_n), and vertical sigma; NaN when its
// covariance is not known. What NMEA's HDOP and MAVLink's horiz_accuracy are made of.
inline double horizontal_sigma_m(const PoseEstimate& p) {
  const Eigen::Matrix3d& c = p.covariance_enu;
  return c.allFinite() ? std::sqrt(std::max(0.0, c(0, 0) + c(1, 1))) : NAN;
}
inline double vertical_sigma_m(const PoseEstimate& p) {
  const Eigen::Matrix3d& c = p.covariance_enu;
  return c.allFinite() ? std::sqrt(std::max(0.0, c(2, 2))) : NAN;
}

// A relative motion between two camera frames (visual odometry): the camera's displacement in
// world ENU from the previous frame to this one, with its covariance.
struct Displacement {
  bool valid = false;
  std::string reason;                                          // why invalid; empty when valid
  Eigen::Vector3d delta_enu = Eigen::Vector3d::Zero();         // m, east/north/up
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Constant(NAN);  // m^2
  double dt_s = 0;                                             // time since the previous frame
  double heading_deg = NAN;  // the attitude heading the displacement was rotated with (compass)
  int inliers = 0, matches = 0;
  double scale_ratio = NAN;  // previous / current height seen by the images (1 = level flight)
};

struct Detection2D {
  std::string camera_id;
  std::int64_t frame = -1;  // the camera's frame number, when the source knows it
  double x_px = NAN, y_px = NAN;  // centre of the detection
  double width_px = 0, height_px = 0;
  double score = 0;
};

// Where a camera set saw the same object at one time: one pixel per camera, in the order of
// the node's camera ports (the ground stereo tracker's synchronized detections).
struct PixelSet {
  std::vector<std::string> camera_ids;
  std::vector<Eigen::Vector2d> pixels;  // at the set's time (each camera's brought to it)
  double skew_s = 0;        // the widest gap between the set's frames before they were brought to one time
  bool interpolated = false;  // every camera's pixel was interpolated between two of its frames
};

struct Track3D {
  Eigen::Vector3d position_m = Eigen::Vector3d::Constant(NAN);  // in the tracker's world frame
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Constant(NAN);
  std::string method;  // "triangulation", "svr", "truth", ...
  // "measured" (one set of detections), "ok" (filtered, updated now), "occluded" (predicted
  // through a gap in the detections), "lost"; empty when the producer does not say.
  std::string status;
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Constant(NAN);  // when a filter estimates it
  double reprojection_rms_px = NAN;                                  // triangulation only
};

// A swarm member's state as it shares it over a link (the packet's timestamp is its time):
// where its own localization puts it, how fast it goes, where it faces, and how sure it is.
struct AgentState {
  std::string agent_id;
  FixStatus status = FixStatus::kLost;                // of its own localization
  double lat_deg = NAN, lon_deg = NAN, alt_m = NAN;    // WGS84 (alt ellipsoidal)
  double east_m = NAN, north_m = NAN;                  // UTM (utm_zone) or local ENU (utm_zone 0)
  int utm_zone = 0;
  bool north_hemisphere = true;
  double heading_deg = NAN;                                        // compass, clockwise from north
  Eigen::Vector3d velocity_enu = Eigen::Vector3d::Constant(NAN);  // m/s
  Eigen::Matrix3d covariance_enu = Eigen::Matrix3d::Constant(NAN);  // m^2, position
};

// A command for a vehicle: go to (east, north, up) at velocity, facing heading; or hold where
// it is (mode "hold", with the reason).
struct Setpoint {
  std::string mode = "follow";  // "follow" | "hold"
  std::string reason;           // why holding; empty when following
  double east_m = NAN, north_m = NAN, up_m = NAN;  // same frame as the states it came from
  int utm_zone = 0;
  bool north_hemisphere = true;
  Eigen::Vector3d velocity_enu = Eigen::Vector3d::Constant(NAN);  // m/s
  double heading_deg = NAN;
  double separation_m = NAN;  // distance to the leader
  double along_error_m = NAN;  // how far behind its slot the vehicle is (eq. 4's delta L)
};

}  // namespace skyfix::msg

namespace skyfix {

template <>
struct MessageTraits<msg::PoseEstimate> {
  static constexpr const char* kName = "PoseEstimate";
  static constexpr const char* kDoc = "position and heading with covariance, status and source";
  static void csv_header(std::vector<std::string>& c) {
    c.insert(c.end(), {"image", "status", "lat", "lon", "alt_m", "east_m", "north_m", "utm_zone", "heading_deg",
                       "inliers", "std_east_m", "std_north_m", "std_up_m", "ve_mps", "vn_mps", "vu_mps", "pitch_deg",
                       "roll_deg", "agl_m", "ground_alt_m", "std_ground_m", "ground_source", "source", "reason"});
  }
  static constexpr const char* kCsvText = "image,status,ground_source,source,reason";
  static void csv_row(const msg::PoseEstimate& m, std::vector<std::string>& c);
  // "fix": foxglove.LocationFix (the Map panel), "pose": foxglove.PoseInFrame in the UTM zone's
  // (or the local ENU) frame; both only when the estimate is ok.
  static void foxglove(const msg::PoseEstimate& m, Timestamp t, FoxgloveViews& v);
  static void serialize(const msg::PoseEstimate& m, WireWriter& w);
  static msg::PoseEstimate deserialize(WireReader& r);
};

template <>
struct MessageTraits<msg::Displacement> {
  static constexpr const char* kName = "Displacement";
  static constexpr const char* kDoc = "camera displacement between two frames in ENU, with covariance (odometry)";
  static void csv_header(std::vector<std::string>& c) {
    c.insert(c.end(), {"valid", "dt_s", "de_m", "dn_m", "du_m", "sigma_e_m", "sigma_n_m", "sigma_u_m", "heading_deg",
                       "inliers", "matches", "scale_ratio", "reason"});
  }
  static constexpr const char* kCsvText = "reason";
  static void csv_row(const msg::Displacement& m, std::vector<std::string>& c) {
    push_cells(c, {double(m.valid), m.dt_s, m.delta_enu.x(), m.delta_enu.y(), m.delta_enu.z(),
                   std::sqrt(m.covariance(0, 0)), std::sqrt(m.covariance(1, 1)), std::sqrt(m.covariance(2, 2)),
                   m.heading_deg, double(m.inliers), double(m.matches), m.scale_ratio});
    c.push_back(m.reason);
  }
};

template <>
struct MessageTraits<msg::Detection2D> {
  static constexpr const char* kName = "Detection2D";
  static constexpr const char* kDoc = "an object detected in one camera's image";
  static void csv_header(std::vector<std::string>& c) {
    c.insert(c.end(), {"camera_id", "frame", "x_px", "y_px", "width_px", "height_px", "score"});
  }
  static constexpr const char* kCsvText = "camera_id";
  static void csv_row(const msg::Detection2D& m, std::vector<std::string>& c) {
    c.push_back(m.camera_id);
    c.push_back(std::to_string(m.frame));
    push_cells(c, {m.x_px, m.y_px, m.width_px, m.height_px, m.score});
  }
};

template <>
struct MessageTraits<msg::PixelSet> {
  static constexpr const char* kName = "PixelSet";
  static constexpr const char* kDoc = "one object's pixel in each of several cameras at one time (synchronized detections)";
  static constexpr int kCsvCameras = 4;  // columns cam0_x .. cam3_y; a set's missing cameras are empty
  static void csv_header(std::vector<std::string>& c) {
    for (int k = 0; k < kCsvCameras; ++k) {
      c.push_back("cam" + std::to_string(k) + "_x");
      c.push_back("cam" + std::to_string(k) + "_y");
    }
    c.insert(c.end(), {"skew_ms", "interpolated"});
  }
  static void csv_row(const msg::PixelSet& m, std::vector<std::string>& c) {
    for (int k = 0; k < kCsvCameras; ++k) {
      const bool has = k < static_cast<int>(m.pixels.size());
      push_cells(c, {has ? m.pixels[k].x() : NAN, has ? m.pixels[k].y() : NAN});
    }
    push_cells(c, {m.skew_s * 1e3, double(m.interpolated)});
  }
};

template <>
struct MessageTraits<msg::Track3D> {
  static constexpr const char* kName = "Track3D";
  static constexpr const char* kDoc = "a 3D position of a tracked object with covariance";
  static msg::Track3D interpolate(const msg::Track3D& a, const msg::Track3D& b, double t) {
    msg::Track3D o = t < 0.5 ? a : b;
    o.position_m = a.position_m + t * (b.position_m - a.position_m);
    return o;
  }
  static void csv_header(std::vector<std::string>& c) {
    c.insert(c.end(), {"x_m", "y_m", "z_m", "std_x_m", "std_y_m", "std_z_m", "vx_mps", "vy_mps", "vz_mps",
                       "reprojection_px", "status", "method"});
  }
  static constexpr const char* kCsvText = "status,method";
  // "pose": foxglove.PoseInFrame in the tracker's world frame ("ground").
  static void foxglove(const msg::Track3D& m, Timestamp t, FoxgloveViews& v) {
    if (m.position_m.allFinite())
      v.add("pose", "foxglove.PoseInFrame", foxglove_pose_in_frame(t, "ground", m.position_m, Eigen::Quaterniond::Identity()));
  }
  static void csv_row(const msg::Track3D& m, std::vector<std::string>& c) {
    push_cells(c, {m.position_m.x(), m.position_m.y(), m.position_m.z(), std::sqrt(m.covariance(0, 0)),
                   std::sqrt(m.covariance(1, 1)), std::sqrt(m.covariance(2, 2)), m.velocity_mps.x(),
                   m.velocity_mps.y(), m.velocity_mps.z(), m.reprojection_rms_px});
    c.push_back(m.status);
    c.push_back(m.method);
  }
  static void serialize(const msg::Track3D& m, WireWriter& w) {
    w.put_doubles(m.position_m.data(), 3);
    w.put_doubles(m.covariance.data(), 9);
    w.put_string(m.method);
    w.put_string(m.status);
    w.put_doubles(m.velocity_mps.data(), 3);
    w.put_doubles(&m.reprojection_rms_px, 1);
  }
  static msg::Track3D deserialize(WireReader& r) {
    msg::Track3D m;
    r.get_doubles(m.position_m.data(), 3);
    r.get_doubles(m.covariance.data(), 9);
    m.method = r.get_string();
    m.status = r.get_string();
    r.get_doubles(m.velocity_mps.data(), 3);
    r.get_doubles(&m.reprojection_rms_px, 1);
    return m;
  }
};

template <>
struct MessageTraits<msg::AgentState> {
  static constexpr const char* kName = "AgentState";
  static constexpr const char* kDoc = "a swarm member's shared state: position, altitude, velocity, heading, fix status, covariance";
  static msg::AgentState interpolate(const msg::AgentState& a, const msg::AgentState& b, double t) {
    msg::AgentState o = t < 0.5 ? a : b;
    o.east_m = a.east_m + t * (b.east_m - a.east_m);
    o.north_m = a.north_m + t * (b.north_m - a.north_m);
    o.alt_m = a.alt_m + t * (b.alt_m - a.alt_m);
    o.velocity_enu = a.velocity_enu + t * (b.velocity_enu - a.velocity_enu);
    return o;
  }
  static void csv_header(std::vector<std::string>& c) {
    c.insert(c.end(), {"agent_id", "status", "lat", "lon", "alt_m", "east_m", "north_m", "utm_zone", "heading_deg",
                       "ve_mps", "vn_mps", "vu_mps", "std_east_m", "std_north_m", "std_up_m"});
  }
  static constexpr const char* kCsvText = "agent_id,status";
  static void csv_row(const msg::AgentState& m, std::vector<std::string>& c);
  // "fix": foxglove.LocationFix, when its localization is ok.
  static void foxglove(const msg::AgentState& m, Timestamp t, FoxgloveViews& v) {
    if (m.status == msg::FixStatus::kOk && std::isfinite(m.lat_deg) && std::isfinite(m.lon_deg))
      v.add("fix", "foxglove.LocationFix",
            foxglove_location_fix(t, m.agent_id, m.lat_deg, m.lon_deg, m.alt_m, m.covariance_enu));
  }
  static void serialize(const msg::AgentState& m, WireWriter& w);
  static msg::AgentState deserialize(WireReader& r);
};

template <>
struct MessageTraits<msg::Setpoint> {
  static constexpr const char* kName = "Setpoint";
  static constexpr const char* kDoc = "a position, velocity and heading command for a vehicle, or hold (with the reason)";
  static void csv_header(std::vector<std::string>& c) {
    c.insert(c.end(), {"mode", "east_m", "north_m", "up_m", "utm_zone", "ve_mps", "vn_mps", "vu_mps", "heading_deg",
                       "separation_m", "along_error_m", "reason"});
  }
  static constexpr const char* kCsvText = "mode,reason";
  static void csv_row(const msg::Setpoint& m, std::vector<std::string>& c);
  static void serialize(const msg::Setpoint& m, WireWriter& w);
  static msg::Setpoint deserialize(WireReader& r);
};

}  // namespace skyfix
