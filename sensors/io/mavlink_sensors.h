// What MAVLink's sensor and estimate messages mean in skyfix's terms, both ways: the
// conversions mavlink_source and mavlink_sink make, as functions that are tested on their own.
//
// In: HIGHRES_IMU (SI units), SCALED_IMU and RAW_IMU (mG and mrad/s: ArduPilot fills RAW_IMU with
// the same scaled units, PX4 does not send it), ATTITUDE_QUATERNION and ATTITUDE (body FRD to
// NED), SCALED_PRESSURE (hPa, turned into a height with the standard atmosphere), GPS_RAW_INT
// (alt_ellipsoid when the autopilot fills it, else its MSL altitude; h_acc/v_acc as 1-sigma)
// and GLOBAL_POSITION_INT (the autopilot's own estimate).
// Out: GPS_INPUT (ArduPilot's GPS1_TYPE = 14), ODOMETRY and VISION_POSITION_ESTIMATE (a local
// NED frame about an origin), STATUSTEXT, and the requests (SET_MESSAGE_INTERVAL, TIMESYNC).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "skyfix/core/base/time.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/core/params/params.h"
#include "skyfix/sensors/io/mavlink_messages.h"

namespace skyfix::mavlink {

// MAVLink ids skyfix uses.
namespace id {
constexpr std::uint32_t kHeartbeat = 0, kSystemTime = 2, kGpsRawInt = 24, kScaledImu = 26, kRawImu = 27,
                        kScaledPressure = 29, kAttitude = 30, kAttitudeQuaternion = 31, kGlobalPositionInt = 33,
                        kSetGpsGlobalOrigin = 48, kCommandLong = 76, kCommandAck = 77, kVisionPositionEstimate = 102, kHighresImu = 105,
                        kTimesync = 111, kGpsInput = 232, kStatustext = 253, kOdometry = 331;
constexpr std::uint16_t kCmdSetMessageInterval = 511;
}  // namespace id

// MAVLink's GPS_FIX_TYPE (which ArduPilot's logs write as GPS Status too) as skyfix's fix_type:
// 0 none, 2 2D, 3 3D (also DGPS, static, PPP), 4 RTK fixed, 5 RTK float.
int fix_type_from_gps_fix_type(int t);

// The standard atmosphere (ISA, troposphere): the height of pressure p above the level of
// pressure p0, and back.
double isa_height_m(double p_pa, double p0_pa);
double isa_pressure_pa(double height_m, double p0_pa);

// A sensor message's own time: boot nanoseconds, or Unix nanoseconds when its time_usec is after
// 2001 (MAVLink's rule: a receiver tells the two by their magnitude).
struct SampleTime {
  std::int64_t ns = 0;
  bool unix_time = false;
};
// For a message with time_boot_ms or time_usec; nullopt for others.
std::optional<SampleTime> sample_time(const Message& m);

// HIGHRES_IMU (when its accelerometer and gyro fields are marked updated), SCALED_IMU, RAW_IMU.
std::optional<msg::ImuSample> imu_from(const Message& m);
// ATTITUDE_QUATERNION or ATTITUDE; nullopt for a non-finite or zero quaternion.
std::optional<msg::Attitude> attitude_from(const Message& m);
// SCALED_PRESSURE: pressure in Pa and the height above the level of p0.
msg::BaroSample baro_from(const Message& m, double p0_pa);
// GPS_RAW_INT. `ellipsoidal` says whether alt_ellipsoid was there (else alt_m is MSL).
msg::GnssFix gnss_from_gps_raw(const Message& m, bool* ellipsoidal = nullptr);
// GLOBAL_POSITION_INT: the autopilot's fused position (MSL altitude), fix_type 3.
msg::GnssFix gnss_from_global_position(const Message& m);

// Requests.
Message set_message_interval(std::uint8_t target_system, std::uint8_t target_component, std::uint32_t msgid,
                             double rate_hz);
Message timesync_request(std::int64_t now_ns);
// The EKF origin of an autopilot navigating without GPS (ArduPilot needs one for ODOMETRY):
// the local frame's origin, altitude as MSL (ellipsoidal - geoid_height_m) in mm.
Message gps_global_origin(std::uint8_t target_system, const geo::LatLonAlt& origin, double geoid_height_m);
// skyfix's HEARTBEAT: an onboard controller (MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID).
Message heartbeat_onboard_controller();
enum class Severity : std::uint8_t { kEmergency, kAlert, kCritical, kError, kWarning, kNotice, kInfo, kDebug };
Message statustext(Severity s, const std::string& text);

// How GPS_INPUT is filled; mavlink_sink's parameters of the same names.
struct GpsInputOptions {
  int satellites = 10;
  double uere_m = 1.0;
  double geoid_height_m = 0;
  int leap_seconds = 18;
  int gps_id = 0;
  bool gps_yaw = false;
  template <class O>
  static void declare_fields(Schema<O>& s);
};

template <class O>
void GpsInputOptions::declare_fields(Schema<O>& s) {
  using T = GpsInputOptions;
  s.template param<int>("satellites", &T::satellites)
      .range(0, 255)
      .doc("GPS_INPUT satellites_visible (ArduPilot wants >= 6)");
  s.template param<double>("uere_m", &T::uere_m)
      .range(0.01, 100)
      .unit("m")
      .doc("GPS_INPUT HDOP = horizontal 1-sigma / uere_m");
  s.template param<double>("geoid_height_m", &T::geoid_height_m)
      .range(-120, 100)
      .unit("m")
      .doc("the geoid's height above the ellipsoid at the site (N): GPS_INPUT alt (MSL) = the estimate's "
           "ellipsoidal height - N");
  s.template param<int>("leap_seconds", &T::leap_seconds)
      .range(0, 60)
      .unit("s")
      .doc("GPS time - UTC, for GPS_INPUT's week and ms");
  s.template param<int>("gps_id", &T::gps_id)
      .range(0, 1)
      .doc("GPS_INPUT gps_id: which of the autopilot's GPS instances skyfix is (1: GPS2_TYPE = 14, beside a real GNSS)");
  s.template param<bool>("gps_yaw", &T::gps_yaw)
      .doc("send the fused heading as GPS_INPUT yaw (ArduPilot EK3_SRC1_YAW = 2)");
}

// GPS_INPUT of an estimate at UTC time t. Not ok: fix_type 1 (no fix). Accuracies are the
// estimate's sigmas (horizontal: sqrt(var_e + var_n), vertical: sqrt(var_u)); what is not known
// is flagged in ignore_flags.
Message gps_input_from(const msg::PoseEstimate& p, Timestamp t, const GpsInputOptions& o);

// The local frame of ODOMETRY and VISION_POSITION_ESTIMATE: x north, y east, z down (metres)
// about an origin (the first ok estimate, or one given).
class LocalNed {
 public:
  explicit LocalNed(const geo::LatLonAlt& origin) : enu_(origin) {}
  Eigen::Vector3d ned(double lat_deg, double lon_deg, double alt_m) const;
  const geo::LatLonAlt& origin() const { return enu_.origin(); }

 private:
  geo::LocalEnu enu_;
};

struct ExternalNavOptions {
  // ODOMETRY's frame_id: MAV_FRAME_LOCAL_FRD (20, what ArduPilot takes) or MAV_FRAME_LOCAL_NED (1,
  // for PX4: the axes are north-east-down either way).
  std::uint8_t frame_id = 20;
  double attitude_std_deg = 2;  // roll and pitch sigma put in the covariance
  int reset_counter = 0;        // raised by the caller when the estimate jumps
};
// ODOMETRY (frame_id LOCAL_FRD or LOCAL_NED, NED axes about the origin; child BODY_FRD) of an ok estimate;
// q_ned_body the attitude when known (else the estimate's heading with level roll and pitch,
// else unknown: q[0] NaN). Quality: 100 / (1 + horizontal sigma / 5 m).
Message odometry_from(const msg::PoseEstimate& p, Timestamp t, const LocalNed& frame,
                      const std::optional<Eigen::Quaterniond>& q_ned_body, const ExternalNavOptions& o);
Message vision_position_from(const msg::PoseEstimate& p, Timestamp t, const LocalNed& frame,
                             const std::optional<Eigen::Quaterniond>& q_ned_body, const ExternalNavOptions& o);

}  // namespace skyfix::mavlink
