// NMEA 0183 sentences for a position estimate, as a GPS receiver sends them, so that an
// autopilot or gpsd can take skyfix as its GPS.
//
//   NmeaEncoder enc(NmeaOptions{});
//   for (const std::string& line : enc.encode(t_ns, pose)) port.write(line);   // "$GPGGA,...*hh\r\n"
//
// Sentences (talker GP, NMEA 2.3):
//   GGA  time, latitude/longitude (ddmm.mmmmmmm: 1e-7 minutes, 2e-9 degrees), fix quality,
//        satellites, HDOP, altitude, geoid separation 0 (the altitude is the estimate's
//        ellipsoidal height: no geoid model is applied)
//   RMC  time, status A/V, position, speed (knots) and course over ground (the estimate's
//        velocity when it has one, as the fusion filter's does; else from consecutive
//        estimates), date, mode A (autonomous) / E (estimated) / N (not valid)
//   GSA  3D/2D/no fix, PDOP, HDOP, VDOP            (optional)
//   VTG  course and speed                           (optional)
// DOPs from the covariance: HDOP = sqrt(var_e + var_n) / uere_m, VDOP = sigma_u / uere_m,
// PDOP = sqrt(HDOP^2 + VDOP^2): a receiver's error is about DOP x UERE.
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "skyfix/core/base/time.h"
#include "skyfix/core/msg/estimates.h"

namespace skyfix {

struct NmeaOptions {
  bool gsa = true, vtg = true;
  int quality = 1;        // GGA fix quality of an ok estimate (1 GPS, 6 dead reckoning)
  int satellites = 10;    // GGA satellites in use (autopilots often want at least 6)
  double uere_m = 1.0;    // user equivalent range error: DOP = sigma / uere
  double min_hdop = 0.5;  // floor (some consumers distrust 0)
};

// "*hh" checksum: XOR of the bytes between '$' and '*'.
std::string nmea_checksum(const std::string& body);
// Wraps a sentence body ("GPGGA,...") as "$body*hh\r\n".
std::string nmea_sentence(const std::string& body);
// Degrees as NMEA (d)ddmm.mmmmmmm and the hemisphere letter.
std::string nmea_angle(double degrees, bool latitude);

// One sentence read back (GGA or RMC, any talker): what a GPS consumer takes from it.
struct NmeaFix {
  std::string type;                  // "GGA", "RMC"
  double seconds_of_day = NAN;       // UTC hhmmss.ss as seconds since midnight
  bool has_position = false;
  double lat_deg = NAN, lon_deg = NAN;
  double alt_m = NAN;                // GGA: above mean sea level
  double geoid_sep_m = NAN;          // GGA: the geoid above the ellipsoid (alt_m + this: ellipsoidal height)
  int quality = 0;                   // GGA fix quality; RMC: 1 when status A, else 0
  int satellites = 0;                // GGA
  double hdop = NAN;                 // GGA
  double speed_knots = NAN, course_deg = NAN;  // RMC
  int day = 0, month = 0, year = 0;  // RMC date (yy below 80: 20yy, else 19yy)
};
// Parses one sentence ("$GPGGA,...*hh", with or without CR LF). nullopt with `problem` when
// it is not NMEA, its checksum is wrong, its type is not GGA or RMC, or a field is malformed.
enum class NmeaProblem { kNone, kNotNmea, kChecksum, kOtherType, kMalformed };
std::optional<NmeaFix> parse_nmea(const std::string& line, std::string* problem = nullptr,
                                  NmeaProblem* kind = nullptr);

class NmeaEncoder {
 public:
  explicit NmeaEncoder(const NmeaOptions& o) : o_(o) {}
  // The sentences for one estimate at `t_ns` (Unix epoch nanoseconds). Estimates whose status
  // is not ok give GGA quality 0 and RMC status V, with no position.
  std::vector<std::string> encode(Timestamp t_ns, const msg::PoseEstimate& pose);

 private:
  NmeaOptions o_;
  bool have_prev_ = false;
  Timestamp prev_t_ = 0;
  double prev_lat_ = 0, prev_lon_ = 0;
  double speed_mps_ = 0, course_deg_ = 0;
};

}  // namespace skyfix
