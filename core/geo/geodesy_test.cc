#include "skyfix/core/geo/geodesy.h"

#include <gtest/gtest.h>

#include <cmath>

namespace skyfix::geo {
namespace {

// Metres between two geographic points, by going through one UTM zone (fine at these scales).
double round_trip_error_m(const LatLon& p, int force_zone = -1) {
  const UtmCoord u = to_utm(p, force_zone);
  const LatLon q = from_utm(u);
  const UtmCoord v = to_utm(q, u.zone);
  return std::hypot(u.easting_m - v.easting_m, u.northing_m - v.northing_m);
}

}  // namespace

TEST(Geodesy, UtmRoundTripsWithinAMillimetre) {
  for (double lat = -79.5; lat <= 83.5; lat += 7.3)
    for (double lon = -179.5; lon <= 179.5; lon += 11.1) EXPECT_LT(round_trip_error_m({lat, lon}), 1e-3) << lat << "," << lon;
}

TEST(Geodesy, ZoneBoundariesAndForcedZones) {
  // 6 deg E is the boundary between zones 31 and 32.
  EXPECT_EQ(utm_zone({45, 5.9999}), 31);
  EXPECT_EQ(utm_zone({45, 6.0001}), 32);
  // Norway (32V widened west) and Svalbard exceptions.
  EXPECT_EQ(utm_zone({60, 4}), 32);
  EXPECT_EQ(utm_zone({78, 10}), 33);
  // A point just across the boundary, forced into the neighbouring zone, still round-trips.
  EXPECT_LT(round_trip_error_m({45, 6.2}, 31), 1e-3);
  EXPECT_LT(round_trip_error_m({45, 5.8}, 32), 1e-3);
  EXPECT_EQ(to_utm({45, 6.2}, 31).zone, 31);
  // Across the antimeridian.
  EXPECT_EQ(utm_zone({0.5, 179.9}), 60);
  EXPECT_EQ(utm_zone({0.5, -179.9}), 1);
  EXPECT_LT(round_trip_error_m({0.5, -179.9}, 60), 1e-3);
}

TEST(Geodesy, BothHemispheres) {
  // Expected values from PROJ, an independent implementation:
  //   echo "151.2093 -33.8688" | gdaltransform -s_srs EPSG:4326 -t_srs EPSG:32756
  const UtmCoord s = to_utm({-33.8688, 151.2093});  // Sydney: 56H
  EXPECT_EQ(s.zone, 56);
  EXPECT_FALSE(s.north);
  EXPECT_NEAR(s.easting_m, 334368.633648, 1e-3);
  EXPECT_NEAR(s.northing_m, 6250948.345385, 1e-3);
  //   echo "-99.1 47.0" | gdaltransform -s_srs EPSG:4326 -t_srs EPSG:32614
  const UtmCoord n = to_utm({47.0, -99.1});  // the naip-nd tile: 14N
  EXPECT_EQ(n.zone, 14);
  EXPECT_TRUE(n.north);
  EXPECT_NEAR(n.easting_m, 492397.442673, 1e-3);
  EXPECT_NEAR(n.northing_m, 5205168.962308, 1e-3);
  EXPECT_EQ(utm_epsg(14, true), 32614);
  EXPECT_EQ(utm_epsg(56, false), 32756);
  EXPECT_LT(round_trip_error_m({-0.0001, 30}), 1e-3);
  EXPECT_LT(round_trip_error_m({0.0001, 30}), 1e-3);
}

TEST(Geodesy, LocalEnuAxesAndRoundTrip) {
  const LocalEnu enu({47.0, 8.5, 400});
  const Eigen::Vector3d north = enu.forward({47.001, 8.5, 400});
  EXPECT_NEAR(north.x(), 0, 1e-6);
  EXPECT_NEAR(north.y(), 111.2, 0.2);  // one milli-degree of latitude
  EXPECT_LT(north.z(), 0.01);          // curvature: ~1 mm down
  const Eigen::Vector3d east = enu.forward({47.0, 8.501, 400});
  EXPECT_GT(east.x(), 75);
  EXPECT_NEAR(east.y(), 0, 0.01);
  const Eigen::Vector3d x(1234.5, -987.6, 55.5);
  const LatLonAlt p = enu.reverse(x);
  EXPECT_LT((enu.forward(p) - x).norm(), 1e-6);
}

TEST(Geodesy, HeadingConvention) {
  EXPECT_NEAR(heading_deg_to_enu_yaw_rad(0), M_PI / 2, 1e-12);    // north
  EXPECT_NEAR(heading_deg_to_enu_yaw_rad(90), 0, 1e-12);          // east
  EXPECT_NEAR(heading_deg_to_enu_yaw_rad(180), -M_PI / 2, 1e-12); // south
  EXPECT_NEAR(enu_yaw_rad_to_heading_deg(M_PI), 270, 1e-9);       // west
  for (double h = 0; h < 360; h += 17.5) EXPECT_NEAR(enu_yaw_rad_to_heading_deg(heading_deg_to_enu_yaw_rad(h)), h, 1e-9);
  EXPECT_EQ(wrap_360(-10), 350);
  EXPECT_NEAR(wrap_pi(3 * M_PI), M_PI, 1e-12);
}

// Convergence checked numerically: true north, stepped in latitude and projected, has the
// grid bearing -gamma.
TEST(Geodesy, GridConvergenceIsTheGridBearingOfTrueNorth) {
  for (const LatLon p : {LatLon{47.0, 9.0}, LatLon{47.0, 11.5}, LatLon{47.02, -99.17}, LatLon{-33.9, 18.4}}) {
    const UtmCoord a = to_utm(p), b = to_utm({p.lat_deg + 1e-5, p.lon_deg}, a.zone);
    const double grid_bearing_of_true_north = std::atan2(b.easting_m - a.easting_m, b.northing_m - a.northing_m) * 180 / M_PI;
    EXPECT_NEAR(grid_convergence_deg(p), -grid_bearing_of_true_north, 1e-4) << p.lat_deg << "," << p.lon_deg;
  }
  EXPECT_NEAR(grid_convergence_deg({47.0, 9.0}), 0.0, 1e-9);  // zone 32's central meridian
}

}  // namespace skyfix::geo
