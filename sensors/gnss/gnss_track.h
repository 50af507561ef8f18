// GNSS tracks: time-tagged antenna positions (with velocity and attitude when the log has
// them), read from CSV, PX4 ULog or NMEA 0183 logs, and interpolated at any time, such as a
// camera exposure.
//
//   GnssTrack track = read_gnss_track("flight.csv");            // or .ulg, .nmea
//   TrackInterpolator at(track, Interpolation::kHermite);
//   std::optional<TrackState> s = at.state(exposure_ns);        // nullopt outside the track
//   Eigen::Vector3d p = s->p_enu;                               // metres in at.frame()
//
// Interpolation (in a local ENU frame at the track's first sample, so that metres are metres):
//   linear   p(t) = p0 + (p1 - p0) u,  u = (t - t0) / (t1 - t0)
//   hermite  the cubic through p0, p1 with velocities v0, v1 at the ends (the log's
//            velocities when it has them, else central differences of the neighbours):
//            p(t) = h00 p0 + h10 dt v0 + h01 p1 + h11 dt v1
//            h00 = 2u^3 - 3u^2 + 1, h10 = u^3 - 2u^2 + u, h01 = -2u^3 + 3u^2, h11 = u^3 - u^2.
//            On a turn at 5 m/s between 20 Hz fixes the linear chord is off by up to
//            a dt^2 / 8 (1 cm at 3 m/s^2); the cubic by O(dt^4).
// Attitude is interpolated by slerp between the samples' attitudes.
// A time before the first sample, after the last, or in a gap longer than `max_gap_s` has no
// state: an exposure there is reported, never extrapolated.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "skyfix/core/base/time.h"
#include "skyfix/core/geo/geodesy.h"

namespace skyfix {

struct TrackSample {
  Timestamp t_ns = 0;                              // UTC, nanoseconds since the Unix epoch
  geo::LatLonAlt pos;                              // antenna, WGS84 (alt: ellipsoidal height)
  std::optional<Eigen::Vector3d> vel_enu;          // m/s
  std::optional<Eigen::Quaterniond> q_world_body;  // ENU <- FRD body
};

struct GnssTrack {
  std::string source;                // the file it came from
  std::vector<TrackSample> samples;  // sorted by time, no two at one time
};

// Columns of a CSV track. Empty: the first header (case-insensitive) among the candidates.
//   time   timestamp_ns, t_ns, time_ns, utctime, time_utc, time, timestamp, datetime
//          integer nanoseconds, or seconds since the epoch (a number below 1e12), or text:
//          ISO 8601 UTC ("2013-06-04T17:38:09Z") or the EXIF form ("2013:06:04 17:38:09", read
//          as UTC)
//   lat/lon  lat, latitude, gpslatitude / lon, lng, longitude, gpslongitude (degrees)
//   alt    alt_m, alt, altitude, altitudewgs84, gpsaltitude, height_m (metres, ellipsoidal)
//   velocity  vel_e, vel_n, vel_u (or ve, vn, vu) in m/s, all three or none
//   attitude  yaw_deg/heading, pitch_deg/pitchangle, roll_deg/rollangle (degrees, aerospace
//             Z-Y-X, yaw a compass heading), all three or none; or qw, qx, qy, qz (q_world_body,
//             ENU <- FRD, as `skyfix simulate` writes truth.csv)
struct TrackCsvColumns {
  std::string time, lat, lon, alt;
};

// .ulg: PX4 ULog; .bin: ArduPilot DataFlash; .nmea, .gps, or any file whose first line is a sentence ("$GPGGA,..."):
// NMEA 0183 (GGA with RMC dates); anything else: CSV.
// Throws Error "file:line: ..." naming what is wrong; a track with fewer than two samples is
// an error. Samples out of time order are an error; a repeated time keeps the first sample.
GnssTrack read_gnss_track(const std::filesystem::path& file, const TrackCsvColumns& columns = {});
GnssTrack read_csv_track(const std::filesystem::path& file, const TrackCsvColumns& columns = {});
// vehicle_gps_position (or sensor_gps): lat/lon 1e-7 deg, alt_ellipsoid or alt (mm), vel_*_m_s;
// vehicle_attitude q. Times: time_utc_usec when the receiver gives it (UTC), else the log's
// time since boot. Messages without a 2D or 3D fix (fix_type < 2) are skipped.
GnssTrack read_ulog_track(const std::filesystem::path& file);
// An ArduPilot DataFlash log (.bin): GPS records with a 3D fix, at their GPS week time (GWk, GMS)
// in UTC; Lat, Lng, Alt (ArduPilot logs the MSL altitude: no geoid model is applied); velocity
// from Spd, GCrs and VZ; attitude from the nearest ATT record.
GnssTrack read_dataflash_track(const std::filesystem::path& file, int leap_seconds = 18);
// Exposure times of an ArduPilot log, in UTC: its CAM records (the camera's feedback), else its
// TRIG records, in log order. Throws Error when the log has neither, or no GPS time.
std::vector<Timestamp> read_dataflash_exposures(const std::filesystem::path& file, int leap_seconds = 18);
// GGA (time, position, altitude + geoid separation = ellipsoidal height) with the date of the
// latest RMC (and its speed and course as velocity). Bad checksums are skipped.
GnssTrack read_nmea_track(const std::filesystem::path& file);

// The header names a time column is found by (TrackCsvColumns::time), in order of preference.
const std::vector<std::string>& time_column_names();

// A time cell as UTC nanoseconds: see TrackCsvColumns. nullopt when it is none of the forms.
std::optional<Timestamp> parse_time_cell(const std::string& cell);

enum class Interpolation { kLinear, kHermite };
Interpolation parse_interpolation(const std::string& name);  // "linear" | "hermite"

struct TrackState {
  Eigen::Vector3d p_enu = Eigen::Vector3d::Zero();  // antenna, metres in the track's frame
  Eigen::Vector3d v_enu = Eigen::Vector3d::Zero();
  std::optional<Eigen::Quaterniond> q_world_body;
  double gap_s = 0;  // time between the two samples around t
};

class TrackInterpolator {
 public:
  TrackInterpolator(const GnssTrack& track, Interpolation method, double max_gap_s = 2.0);
  // nullopt outside [first, last] or inside a gap longer than max_gap_s.
  std::optional<TrackState> state(Timestamp t_ns) const;
  // Why state(t) is empty, in words ("before the track starts (17:38:09)"), or "".
  std::string why_not(Timestamp t_ns) const;
  const geo::LocalEnu& frame() const { return frame_; }
  Timestamp start() const { return t_.front(); }
  Timestamp end() const { return t_.back(); }

 private:
  Interpolation method_;
  double max_gap_s_;
  geo::LocalEnu frame_;
  std::vector<Timestamp> t_;
  std::vector<Eigen::Vector3d> p_, v_;
  std::vector<std::optional<Eigen::Quaterniond>> q_;
};

}  // namespace skyfix
