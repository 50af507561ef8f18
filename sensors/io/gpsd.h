// A gpsd client: gpsd's JSON reports (https://gpsd.io/gpsd_json.html) as GNSS fixes.
//
//   GpsdClient c("127.0.0.1", 2947);        // connects, sends ?WATCH={"enable":true,"json":true}
//   while (auto line = c.read_line(100))     // one JSON object per line; nullopt: closed
//     if (auto tpv = parse_gpsd_tpv(*line)) use(*tpv);
//
// parse_gpsd_tpv reads the flat members of one report and ignores nested arrays and objects
// (SKY's satellite list); a line that is not a TPV report, or not JSON, gives nullopt.
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <string_view>

#include "skyfix/core/base/time.h"

namespace skyfix {

struct GpsdTpv {
  std::string device;
  int mode = 0;        // 0 unknown, 1 no fix, 2 2D, 3 3D
  int status = 0;      // 2 DGPS, 3 RTK fixed, 4 RTK float, ... (0: not given)
  Timestamp time = 0;  // the fix's UTC time (ns since 1970); 0: not given
  double lat_deg = NAN, lon_deg = NAN;
  double alt_hae_m = NAN, alt_msl_m = NAN;  // ellipsoidal and mean-sea-level heights (alt: gpsd < 3.20)
  double eph_m = NAN, epv_m = NAN;          // horizontal and vertical error estimates (gpsd: about 95 %)
  double epx_m = NAN, epy_m = NAN;          // longitude and latitude error estimates
  double speed_mps = NAN, track_deg = NAN, climb_mps = NAN;
};

// One gpsd JSON line as a TPV report; nullopt for another class or text that does not parse.
std::optional<GpsdTpv> parse_gpsd_tpv(std::string_view line);

class GpsdClient {
 public:
  // Connects over TCP and asks for JSON reports. Throws Error naming host:port and the reason.
  GpsdClient(const std::string& host, int port);
  ~GpsdClient();
  GpsdClient(const GpsdClient&) = delete;
  GpsdClient& operator=(const GpsdClient&) = delete;

  // The next line, waiting at most timeout_ms: "" when none came in time; nullopt when gpsd
  // closed the connection.
  std::optional<std::string> read_line(int timeout_ms);

 private:
  int fd_ = -1;
  std::string buffer_;
};

}  // namespace skyfix
