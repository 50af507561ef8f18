#include "skyfix/sensors/io/nmea.h"

#include <fmt/format.h>

#include <cmath>
#include <ctime>

#include "skyfix/core/geo/geodesy.h"

namespace skyfix {

std::string nmea_checksum(const std::string& body) {
  unsigned char x = 0;
  for (char c : body) x ^= static_cast<unsigned char>(c);
  return fmt::format("{:02X}", x);
}

std::string nmea_sentence(const std::string& body) { return "$" + body + "*" + nmea_checksum(body) + "\r\n"; }

std::string nmea_angle(double deg, bool latitude) {
  const char hemi = latitude ? (deg < 0 ? 'S' : 'N') : (deg < 0 ? 'W' : 'E');
  double a = std::abs(deg);
  int d = static_cast<int>(a);
  double m = (a - d) * 60;
  if (m >= 59.99999995) {  // would print as 60.0000000
    m = 0;
    ++d;
  }
  return fmt::format(latitude ? "{:02d}{:010.7f},{}" : "{:03d}{:010.7f},{}", d, m, hemi);
}

std::vector<std::string> NmeaEncoder::encode(Timestamp t, const msg::PoseEstimate& p) {
  const std::time_t secs = static_cast<std::time_t>(t / 1000000000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  const double frac = double(t % 1000000000) * 1e-9;
  const std::string hms = fmt::format("{:02d}{:02d}{:05.2f}", tm.tm_hour, tm.tm_min, tm.tm_sec + frac);
  const std::string date = fmt::format("{:02d}{:02d}{:02d}", tm.tm_mday, tm.tm_mon + 1, tm.tm_year % 100);
  const bool ok = p.status == msg::FixStatus::kOk && std::isfinite(p.lat_deg) && std::isfinite(p.lon_deg);
  std::vector<std::string> out;
  if (!ok) {
    out.push_back(nmea_sentence("GPGGA," + hms + ",,,,,0,00,99.9,,M,,M,,"));
    out.push_back(nmea_sentence("GPRMC," + hms + ",V,,,,,,," + date + ",,,N"));
    if (o_.gsa) out.push_back(nmea_sentence("GPGSA,A,1,,,,,,,,,,,,,99.9,99.9,99.9"));
    return out;
  }
  // Speed and course over ground: the estimator's velocity when it has one (a filter), else
  // from the previous estimate.
  if (p.velocity_enu.head<2>().allFinite()) {
    const double ve = p.velocity_enu.x(), vn = p.velocity_enu.y();
    speed_mps_ = std::hypot(ve, vn);
    if (speed_mps_ > 0.05) {
      const int zone = p.utm_zone > 0 ? p.utm_zone : geo::to_utm({p.lat_deg, p.lon_deg}).zone;
      course_deg_ = std::fmod(std::atan2(ve, vn) * 180 / M_PI + geo::grid_convergence_deg({p.lat_deg, p.lon_deg}, zone) + 360, 360);
    }
  } else if (have_prev_ && t > prev_t_) {
    const double dt = (t - prev_t_) * 1e-9;
    const geo::UtmCoord a = geo::to_utm({prev_lat_, prev_lon_});
    const geo::UtmCoord b = geo::to_utm({p.lat_deg, p.lon_deg}, a.zone);
    const double de = b.easting_m - a.easting_m, dn = b.northing_m - a.northing_m;
    speed_mps_ = std::hypot(de, dn) / dt;
    if (speed_mps_ > 0.05) {
      // Grid bearing plus the meridian convergence: true course.
      course_deg_ = std::fmod(std::atan2(de, dn) * 180 / M_PI + geo::grid_convergence_deg({p.lat_deg, p.lon_deg}, a.zone) + 360, 360);
    }
  }
  have_prev_ = true;
  prev_t_ = t;
  prev_lat_ = p.lat_deg;
  prev_lon_ = p.lon_deg;
  const Eigen::Matrix3d& c = p.covariance_enu;
  const double h_sigma = c.allFinite() ? std::sqrt(std::max(0.0, c(0, 0) + c(1, 1))) : NAN;
  const double v_sigma = c.allFinite() ? std::sqrt(std::max(0.0, c(2, 2))) : NAN;
  const double hdop = std::isfinite(h_sigma) ? std::max(o_.min_hdop, h_sigma / o_.uere_m) : 1.0;
  const double vdop = std::isfinite(v_sigma) ? std::max(o_.min_hdop, v_sigma / o_.uere_m) : hdop;
  const bool has_alt = std::isfinite(p.alt_m);
  const std::string lat = nmea_angle(p.lat_deg, true), lon = nmea_angle(p.lon_deg, false);
  const std::string alt = has_alt ? fmt::format("{:.3f}", p.alt_m) : "";
  out.push_back(nmea_sentence(fmt::format("GPGGA,{},{},{},{},{:02d},{:.2f},{},M,0.0,M,,", hms, lat, lon, o_.quality,
                                          o_.satellites, std::min(hdop, 99.9), alt)));
  const double knots = speed_mps_ * 3600 / 1852;
  const char mode = o_.quality == 6 ? 'E' : 'A';
  out.push_back(nmea_sentence(
      fmt::format("GPRMC,{},A,{},{},{:.3f},{:.2f},{},,,{}", hms, lat, lon, knots, course_deg_, date, mode)));
  if (o_.gsa)
    out.push_back(nmea_sentence(fmt::format("GPGSA,A,{},,,,,,,,,,,,,{:.2f},{:.2f},{:.2f}", has_alt ? 3 : 2,
                                            std::min(99.9, std::hypot(hdop, vdop)), std::min(99.9, hdop),
                                            std::min(99.9, vdop))));
  if (o_.vtg)
    out.push_back(nmea_sentence(
        fmt::format("GPVTG,{:.2f},T,,M,{:.3f},N,{:.3f},K,{}", course_deg_, knots, speed_mps_ * 3.6, mode)));
  return out;
}

}  // namespace skyfix
