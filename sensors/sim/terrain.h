// The simulated world's relief: flat (the default), procedural hills, or a DEM GeoTIFF,
// as a Dem on the world's own grid (its UTM CRS), heights WGS84 ellipsoidal. The renderer
// intersects every camera ray with it (true parallax) and the simulator writes it as
// dem.tif beside world.tif.
//
//   TerrainOptions t;  t.kind = "hills";  t.amplitude_m = 200;  t.wavelength_m = 1500;
//   std::shared_ptr<const Dem> dem = make_terrain(t, world, 400);   // 400: [map] ground_alt_m
//
// Hills are a sum of six plane waves (wavelengths 0.6-1.6 x wavelength_m, random directions
// and phases from `seed`) scaled so the heights span exactly ground_alt_m +- amplitude_m over
// the world: relief = 2 x amplitude_m. A DEM is sampled at the posts (its datum as
// DemSpec states it); where it has no height the ground plane stands in, with a warning.
#pragma once

#include <memory>
#include <string>

#include "skyfix/core/params/params.h"
#include "skyfix/sensors/map/dem.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix::sim {

struct TerrainOptions {
  std::string kind = "flat";  // flat | hills | dem
  double amplitude_m = 150;
  double wavelength_m = 1500;
  int seed = 1;
  std::filesystem::path dem;
  std::string dem_datum = "auto";
  double dem_geoid_height_m = std::numeric_limits<double>::quiet_NaN();
  double dem_sigma_m = 0;
  double post_m = 5;
  static void declare(Schema<TerrainOptions>& s);
};

std::shared_ptr<const Dem> make_terrain(const TerrainOptions& o, const GeoRaster& world, double ground_alt_m);

}  // namespace skyfix::sim
