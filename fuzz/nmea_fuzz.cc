// NMEA 0183. Two properties: parse_nmea reads any bytes or refuses them, and what the
// encoder (nmea_sink) writes for any estimate reads back to that estimate: the first 32 bytes
// give a position, an altitude, a time and a covariance.
#include <cmath>
#include <cstring>

#include "fuzz.h"
#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/nmea.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace skyfix;
  const std::string s = fuzz::text(data, size);
  for (std::size_t a = 0; a < s.size();) {  // every line, as a reader of a stream takes them
    const auto b = s.find('\n', a);
    (void)parse_nmea(s.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) break;
    a = b + 1;
  }
  if (size < 32) return 0;
  std::uint64_t u[4];
  std::memcpy(u, data, 32);
  auto unit = [](std::uint64_t x) { return double(x >> 11) / double(1ull << 53); };  // [0, 1)
  msg::PoseEstimate p;
  p.status = msg::FixStatus::kOk;
  p.lat_deg = -89.9 + 179.8 * unit(u[0]);
  p.lon_deg = -179.9 + 359.8 * unit(u[1]);
  p.alt_m = -400 + 9000 * unit(u[2]);
  p.covariance_enu = Eigen::Matrix3d::Identity() * (0.01 + 100 * unit(u[3]));
  const Timestamp t = static_cast<Timestamp>(u[3] % 4102444800ull) * 1000000000;  // 1970..2100
  NmeaEncoder enc(NmeaOptions{});
  for (const std::string& line : enc.encode(t, p)) {
    std::string why;
    NmeaProblem kind;
    const auto f = parse_nmea(line, &why, &kind);
    if (!f) {
      FUZZ_CHECK(kind == NmeaProblem::kOtherType, (line + ": " + why).c_str());
      continue;
    }
    FUZZ_CHECK(f->has_position, line.c_str());
    FUZZ_CHECK(std::abs(f->lat_deg - p.lat_deg) < 1e-8, line.c_str());
    FUZZ_CHECK(std::abs(f->lon_deg - p.lon_deg) < 1e-8, line.c_str());
    FUZZ_CHECK(std::abs(f->seconds_of_day - double(t / 1000000000 % 86400)) < 0.01, line.c_str());
    if (f->type == "GGA") FUZZ_CHECK(std::abs(f->alt_m - p.alt_m) < 1e-3, line.c_str());
  }
  return 0;
}
