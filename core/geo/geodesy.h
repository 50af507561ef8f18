// Geodesy: WGS84 latitude/longitude, UTM, local ENU frames, and the one heading convention.
//
//   UtmCoord u = to_utm({47.0, -99.1});                 // standard zone (14N here)
//   UtmCoord v = to_utm({47.0, -102.01}, u.zone);       // forced into zone 14: one frame per mission
//   LatLon p = from_utm(u);
//
//   LocalEnu enu({47.0, -99.1, 500.0});                  // origin (lat, lon, ellipsoidal h)
//   Eigen::Vector3d x = enu.forward({47.001, -99.1, 510}); // metres east, north, up
//
// Headings: every `heading_deg` / `compass` value in skyfix is a compass heading, degrees
// clockwise from true north, in [0, 360). Every `yaw_rad` is an ENU yaw, radians counter-
// clockwise from east. yaw_enu = pi/2 - heading (converted below, nowhere else).
#pragma once

#include <Eigen/Core>

namespace skyfix::geo {

struct LatLon {
  double lat_deg = 0, lon_deg = 0;
};
struct LatLonAlt {
  double lat_deg = 0, lon_deg = 0, alt_m = 0;  // alt: ellipsoidal height
};

struct UtmCoord {
  double easting_m = 0, northing_m = 0;
  int zone = 0;       // 1..60 (0: UPS, near the poles)
  bool north = true;  // hemisphere of the northing's false origin
};

// Standard zone (including the Norway and Svalbard exceptions) unless `force_zone` is 1..60.
// Forcing a zone keeps a mission that crosses a zone boundary in one metric frame.
// Throws skyfix::Error for latitudes outside [-90, 90].
UtmCoord to_utm(const LatLon& p, int force_zone = -1);
// Throws skyfix::Error for coordinates outside the zone's valid range.
LatLon from_utm(const UtmCoord& u);
// Meridian convergence at `p` in `zone` (default: its standard zone): the bearing of grid
// north, degrees clockwise from true north. A grid bearing plus this is a true bearing.
double grid_convergence_deg(const LatLon& p, int zone = -1);
// The standard zone of a point.
int utm_zone(const LatLon& p);
// "EPSG:326ZZ" (north) or "EPSG:327ZZ" (south).
int utm_epsg(int zone, bool north);

// A local tangent frame: x east, y north, z up, in metres, at a WGS84 origin.
class LocalEnu {
 public:
  explicit LocalEnu(const LatLonAlt& origin);
  ~LocalEnu();
  LocalEnu(const LocalEnu&);
  LocalEnu& operator=(const LocalEnu&);

  Eigen::Vector3d forward(const LatLonAlt& p) const;
  LatLonAlt reverse(const Eigen::Vector3d& enu) const;
  const LatLonAlt& origin() const { return origin_; }

 private:
  struct Impl;
  LatLonAlt origin_;
  Impl* impl_;
};

// Compass heading (deg, clockwise from north) <-> ENU yaw (rad, counter-clockwise from east).
double heading_deg_to_enu_yaw_rad(double heading_deg);
double enu_yaw_rad_to_heading_deg(double yaw_rad);  // in [0, 360)
// Wraps an angle to (-pi, pi].
double wrap_pi(double a);
// Wraps degrees to [0, 360).
double wrap_360(double deg);

}  // namespace skyfix::geo
