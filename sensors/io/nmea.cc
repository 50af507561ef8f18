#include "skyfix/sensors/io/nmea.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <ctime>

#include "skyfix/core/base/strings.h"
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

namespace {

bool to_double(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(v);
}

bool to_int(const std::string& s, int& v) {
  double d = 0;
  if (!to_double(s, d) || d != std::floor(d) || std::abs(d) > 1e6) return false;
  v = static_cast<int>(d);
  return true;
}

// (d)ddmm.mmmm and N/S/E/W as degrees.
bool angle(const std::string& value, const std::string& hemi, bool latitude, double& deg) {
  double v = 0;
  if (!to_double(value, v) || v < 0) return false;
  const double d = std::floor(v / 100), m = v - d * 100;
  if (m >= 60 || d > (latitude ? 90 : 180)) return false;
  deg = d + m / 60;
  if (hemi == (latitude ? "S" : "W")) deg = -deg;
  else if (hemi != (latitude ? "N" : "E")) return false;
  return std::abs(deg) <= (latitude ? 90 : 180);
}

bool time_of_day(const std::string& s, double& out) {
  double v = 0;
  if (s.size() < 6 || !to_double(s, v) || v < 0) return false;
  const double h = std::floor(v / 10000), m = std::floor((v - h * 10000) / 100), sec = v - h * 10000 - m * 100;
  if (h > 23 || m > 59 || sec >= 61) return false;
  out = h * 3600 + m * 60 + sec;
  return true;
}

}  // namespace

std::optional<NmeaFix> parse_nmea(const std::string& line, std::string* problem, NmeaProblem* kind) {
  if (kind) *kind = NmeaProblem::kNone;
  NmeaProblem k = NmeaProblem::kMalformed;
  auto fail = [&](const std::string& why) -> std::optional<NmeaFix> {
    if (problem) *problem = why;
    if (kind) *kind = k;
    return std::nullopt;
  };
  std::string s = line;
  while (!s.empty() && (s.back() == '\r' || s.back() == '\n')) s.pop_back();
  const auto star = s.rfind('*');
  if (s.size() < 9 || s[0] != '$' || star == std::string::npos || star + 3 != s.size()) {
    k = NmeaProblem::kNotNmea;
    return fail("not an NMEA sentence ($...*hh)");
  }
  const std::string body = s.substr(1, star - 1);
  if (nmea_checksum(body) != s.substr(star + 1)) {
    k = NmeaProblem::kChecksum;
    return fail("checksum mismatch");
  }
  const std::vector<std::string> f = split(body, ',');
  if (f[0].size() != 5) return fail("bad sentence type '" + f[0] + "'");
  NmeaFix fix;
  fix.type = f[0].substr(2);
  if (fix.type == "GGA") {
    if (f.size() < 15) return fail("GGA has " + std::to_string(f.size()) + " fields, not 15");
    if (!time_of_day(f[1], fix.seconds_of_day)) return fail("bad GGA time '" + f[1] + "'");
    if (!to_int(f[6], fix.quality) || fix.quality < 0 || fix.quality > 9) return fail("bad GGA quality '" + f[6] + "'");
    if (fix.quality > 0) {
      if (!angle(f[2], f[3], true, fix.lat_deg) || !angle(f[4], f[5], false, fix.lon_deg))
        return fail("bad GGA position");
      fix.has_position = true;
    }
    if (!f[7].empty() && !to_int(f[7], fix.satellites)) return fail("bad GGA satellites '" + f[7] + "'");
    if (!f[8].empty() && !to_double(f[8], fix.hdop)) return fail("bad GGA HDOP '" + f[8] + "'");
    if (!f[9].empty() && !to_double(f[9], fix.alt_m)) return fail("bad GGA altitude '" + f[9] + "'");
    if (!f[11].empty() && !to_double(f[11], fix.geoid_sep_m)) return fail("bad GGA geoid separation '" + f[11] + "'");
    return fix;
  }
  if (fix.type == "RMC") {
    if (f.size() < 12) return fail("RMC has " + std::to_string(f.size()) + " fields, not 12 or more");
    if (!time_of_day(f[1], fix.seconds_of_day)) return fail("bad RMC time '" + f[1] + "'");
    if (f[2] != "A" && f[2] != "V") return fail("bad RMC status '" + f[2] + "'");
    fix.quality = f[2] == "A" ? 1 : 0;
    if (fix.quality) {
      if (!angle(f[3], f[4], true, fix.lat_deg) || !angle(f[5], f[6], false, fix.lon_deg))
        return fail("bad RMC position");
      fix.has_position = true;
      if (!f[7].empty() && !to_double(f[7], fix.speed_knots)) return fail("bad RMC speed '" + f[7] + "'");
      if (!f[8].empty() && !to_double(f[8], fix.course_deg)) return fail("bad RMC course '" + f[8] + "'");
    }
    int date = 0;
    if (f[9].size() != 6 || !to_int(f[9], date)) return fail("bad RMC date '" + f[9] + "'");
    fix.day = date / 10000;
    fix.month = date / 100 % 100;
    fix.year = date % 100 < 80 ? 2000 + date % 100 : 1900 + date % 100;
    if (fix.day < 1 || fix.day > 31 || fix.month < 1 || fix.month > 12) return fail("bad RMC date '" + f[9] + "'");
    return fix;
  }
  k = NmeaProblem::kOtherType;
  return fail("sentence type " + fix.type + " is not read (GGA and RMC are)");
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
  const double h_sigma = horizontal_sigma_m(p), v_sigma = vertical_sigma_m(p);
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
