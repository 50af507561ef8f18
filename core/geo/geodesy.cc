#include "skyfix/core/geo/geodesy.h"

#include <GeographicLib/LocalCartesian.hpp>
#include <GeographicLib/UTMUPS.hpp>

#include <cmath>
#include <string>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix::geo {

UtmCoord to_utm(const LatLon& p, int force_zone) {
  if (!(p.lat_deg >= -90 && p.lat_deg <= 90))
    throw Error("latitude " + std::to_string(p.lat_deg) + " is outside [-90, 90]");
  UtmCoord u;
  try {
    const int setzone = force_zone >= 1 && force_zone <= 60 ? force_zone : GeographicLib::UTMUPS::STANDARD;
    GeographicLib::UTMUPS::Forward(p.lat_deg, p.lon_deg, u.zone, u.north, u.easting_m, u.northing_m, setzone);
  } catch (const GeographicLib::GeographicErr& e) {
    throw Error(std::string("cannot express point in UTM: ") + e.what());
  }
  return u;
}

LatLon from_utm(const UtmCoord& u) {
  LatLon p;
  try {
    GeographicLib::UTMUPS::Reverse(u.zone, u.north, u.easting_m, u.northing_m, p.lat_deg, p.lon_deg);
  } catch (const GeographicLib::GeographicErr& e) {
    throw Error(std::string("invalid UTM coordinate: ") + e.what());
  }
  return p;
}

double grid_convergence_deg(const LatLon& p, int zone) {
  int z = 0;
  bool north = true;
  double x, y, gamma = 0, k = 1;
  const int setzone = zone >= 1 && zone <= 60 ? zone : GeographicLib::UTMUPS::STANDARD;
  try {
    GeographicLib::UTMUPS::Forward(p.lat_deg, p.lon_deg, z, north, x, y, gamma, k, setzone);
  } catch (const GeographicLib::GeographicErr& e) {
    throw Error(std::string("cannot express point in UTM: ") + e.what());
  }
  return gamma;
}

int utm_zone(const LatLon& p) { return GeographicLib::UTMUPS::StandardZone(p.lat_deg, p.lon_deg); }

int utm_epsg(int zone, bool north) { return (north ? 32600 : 32700) + zone; }

struct LocalEnu::Impl {
  GeographicLib::LocalCartesian lc;
};

LocalEnu::LocalEnu(const LatLonAlt& origin)
    : origin_(origin), impl_(new Impl{GeographicLib::LocalCartesian(origin.lat_deg, origin.lon_deg, origin.alt_m)}) {}
LocalEnu::~LocalEnu() { delete impl_; }
LocalEnu::LocalEnu(const LocalEnu& o) : origin_(o.origin_), impl_(new Impl(*o.impl_)) {}
LocalEnu& LocalEnu::operator=(const LocalEnu& o) {
  if (this != &o) {
    origin_ = o.origin_;
    *impl_ = *o.impl_;
  }
  return *this;
}

Eigen::Vector3d LocalEnu::forward(const LatLonAlt& p) const {
  Eigen::Vector3d x;
  impl_->lc.Forward(p.lat_deg, p.lon_deg, p.alt_m, x.x(), x.y(), x.z());
  return x;
}

LatLonAlt LocalEnu::reverse(const Eigen::Vector3d& enu) const {
  LatLonAlt p;
  impl_->lc.Reverse(enu.x(), enu.y(), enu.z(), p.lat_deg, p.lon_deg, p.alt_m);
  return p;
}

double wrap_pi(double a) {
  a = std::remainder(a, 2 * M_PI);
  return a <= -M_PI ? a + 2 * M_PI : a;
}

double wrap_360(double deg) {
  double d = std::fmod(deg, 360.0);
  if (d < 0) d += 360.0;
  return d >= 360.0 ? 0.0 : d;
}

double heading_deg_to_enu_yaw_rad(double heading_deg) { return wrap_pi(M_PI / 2 - heading_deg * M_PI / 180); }
double enu_yaw_rad_to_heading_deg(double yaw_rad) { return wrap_360(90.0 - yaw_rad * 180 / M_PI); }

}  // namespace skyfix::geo
