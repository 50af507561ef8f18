// A GNSS-denied flight over hills (configs/sim/hills.toml: 350 m of relief, 800 m above the
// highest ground, GNSS lost after 10 s) through the shipped pipeline with the DEM
// (configs/vgps_vo_fusion_hills.toml) and without it, scored against the simulator's truth:
// issue 38's acceptance figures (docs/results.md, "Terrain").
#include <gtest/gtest.h>

#include <cstdio>

#include "skyfix/estimators/evaluation/trajectory.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/map/dem.h"
#include "skyfix/sensors/map/geo_raster.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"
#include "skyfix/test/kit/trajectory.h"

namespace skyfix {
namespace {

using testing::score;
using testing::sh;

const std::string kBin = SKYFIX_BIN_DIR;
const std::string kSrc = SKYFIX_SOURCE_DIR;

struct Flight {
  TrajectoryMetrics vgps, odometry, fused;
  std::string log;
};

// The hills pipeline on dataset `ds`, its outputs in `out`, with `sets` added.
Flight fly(const std::filesystem::path& ds, const std::filesystem::path& out, const std::string& sets) {
  Flight r;
  const std::string d = ds.string();
  EXPECT_EQ(sh(kBin + "/skyfix run " + kSrc + "/configs/vgps_vo_fusion_hills.toml --set data.path=" + d +
                   " --set odometry.rig=" + d + "/rig.toml --set map.path=" + d + "/world.tif --set map.dem=" + d +
                   "/dem.tif --set odometry.dem=" + d + "/dem.tif --set vgps_log.path=" + (out / "vgps.csv").string() +
                   " --set odometry_log.path=" + (out / "odo.csv").string() + " --set fused_log.path=" +
                   (out / "fused.csv").string() + " " + sets,
               r.log),
            0)
      << r.log;
  r.vgps = score(ds, out / "vgps.csv");
  r.odometry = score(ds, out / "odo.csv");
  r.fused = score(ds, out / "fused.csv");
  return r;
}

void print(const char* what, const Flight& r) {
  std::printf("%-28s visual GPS %3d fixes, RMSE %.2f m (p50 %.2f); odometry ATE %.1f m (drift %.2f %%); fused ATE %.2f m, "
              "altitude RMSE %.2f m, %.1f %% within 3 sigma\n",
              what, r.vgps.samples, r.vgps.ate_rmse_m, r.vgps.p50_m, r.odometry.ate_rmse_m, r.odometry.drift_pct,
              r.fused.ate_rmse_m, r.fused.vertical_rmse_m, 100 * r.fused.vertical_within_3sigma);
}

TEST(TerrainAccuracy, GnssDeniedFlightOverHillsWithAndWithoutTheDem) {
  testing::TempDir tmp("terrain");
  std::string log;
  const auto hills = tmp / "hills", flat = tmp / "flat";
  for (const auto& [ds, kind] : {std::pair{hills, "hills"}, std::pair{flat, "flat"}})
    ASSERT_EQ(sh(kBin + "/skyfix simulate -q " + kSrc + "/configs/sim/hills.toml --set flight.max_duration_s=150 " +
                     "--set terrain.kind=" + kind + " --set output.path=" + ds.string(),
                 log),
              0)
        << log;
  std::filesystem::create_directories(tmp / "dem");
  std::filesystem::create_directories(tmp / "nodem");
  std::filesystem::create_directories(tmp / "flat_out");
  const Flight dem = fly(hills, tmp / "dem", "");
  const Flight nodem = fly(hills, tmp / "nodem", "--set map.dem= --set odometry.dem=");
  // The flat world the way flat ground was always flown: no DEM, the ground's height stated.
  const Flight plane = fly(flat, tmp / "flat_out", "--set map.dem= --set odometry.dem= --set map.ground_alt_m=400");
  print("hills, with the DEM", dem);
  print("hills, without it", nodem);
  print("flat world, plane", plane);
  // With the DEM: horizontal ATE <= 5 m, altitude RMS <= 3 m.
  EXPECT_LE(dem.fused.ate_rmse_m, 5.0);
  EXPECT_LE(dem.fused.vertical_rmse_m, 3.0);
  // Without the DEM and with no ground height given: the fusion learns the ground while GNSS is
  // good; altitude RMS <= 15 m and the truth inside the stated 3-sigma at >= 99 % of poses.
  EXPECT_LE(nodem.fused.vertical_rmse_m, 15.0);
  EXPECT_GE(nodem.fused.vertical_within_3sigma, 0.99);
  EXPECT_NE(nodem.log.find("above ground"), std::string::npos);
  // Visual GPS single frames over the hills: no worse than 1.5 x the flat world's.
  EXPECT_LE(dem.vgps.ate_rmse_m, 1.5 * plane.vgps.ate_rmse_m);
  EXPECT_GE(dem.vgps.samples, 0.9 * plane.vgps.samples);
  // Odometry over relief: the DEM's height above ground drifts less than the barometer's.
  EXPECT_LT(dem.odometry.ate_rmse_m, 0.6 * nodem.odometry.ate_rmse_m);
}

// Bad DEMs are found by `skyfix validate`, at the node's line, with what to do: one that misses
// the map, one that states no vertical datum; a DEM in another CRS (geographic) that covers the
// map passes.
TEST(TerrainConfig, ValidateChecksTheDemAgainstTheMap) {
  testing::TempDir tmp("terrain_validate");
  cv::Mat img(400, 400, CV_8UC1);
  cv::randu(img, 0, 255);
  const std::string utm = crs_wkt_from_epsg(32632);
  GeoRaster(img, cv::Mat(), {500000, 1, 0, 5200000, 0, -1}, utm).save_geotiff(tmp / "map.tif");
  const cv::Mat flat(50, 50, CV_64F, cv::Scalar(420.0));
  Dem(flat, {600000, 20, 0, 5200000, 0, -20}, utm).save(tmp / "elsewhere.tif");
  // Geographic, around the map (47 N, 9 E is about 500000 E, 5206000 N in zone 32).
  const geo::LatLon c = geo::from_utm({500200, 5199800, 32, true});
  Dem(flat, {c.lon_deg - 0.02, 0.001, 0, c.lat_deg + 0.02, 0, -0.001}, crs_wkt_from_epsg(4326)).save(tmp / "wgs84.tif");
  auto validate = [&](const std::string& dem) {
    return testing::run_shell(kBin + "/skyfix validate " + kSrc + "/configs/vgps.toml --set map.path=" +
                              (tmp / "map.tif").string() + " --set map.dem=" + dem);
  };
  const auto missed = validate((tmp / "elsewhere.tif").string());
  EXPECT_EQ(missed.code, 2) << missed.output;
  EXPECT_NE(missed.output.find("does not cover the map"), std::string::npos) << missed.output;
  const auto ok = validate((tmp / "wgs84.tif").string());
  EXPECT_EQ(ok.output.find("DEM '"), std::string::npos) << ok.output;
  // A DEM that states no datum (written by GDAL without the item, as most are).
  std::string log;
  ASSERT_EQ(sh("gdal_translate -q -mo SKYFIX_VERTICAL_DATUM= " + (tmp / "wgs84.tif").string() + " " +
                   (tmp / "nodatum.tif").string(),
               log),
            0)
      << log;
  const auto nodatum = validate((tmp / "nodatum.tif").string());
  EXPECT_EQ(nodatum.code, 2) << nodatum.output;
  EXPECT_NE(nodatum.output.find("dem_datum"), std::string::npos) << nodatum.output;
}

}  // namespace
}  // namespace skyfix
