// A procedural, seeded world: fields, roads, buildings, water and trees, as a georeferenced
// raster in UTM. The same seed gives the same world, pixel for pixel.
//
//   WorldOptions o;            // 4096 x 4096 px at 0.5 m: 2 km x 2 km around (47.0 N, 8.0 E)
//   GeoRaster world = generate_world(o);
//   world.save_geotiff("world.tif");
//
// The texture is made to be rich at every scale a downward camera sees from 30 to 300 m:
// parcels with crop rows, paths, roads with markings, building blocks with shadows, tree
// crowns and lakes, over multi-octave value noise.
#pragma once

#include <cstdint>

#include "skyfix/core/params/params.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix::sim {

struct WorldOptions {
  int seed = 1;
  int size_px = 4096;
  double gsd_m = 0.5;
  double center_lat_deg = 47.0;
  double center_lon_deg = 8.0;
  int fields = 90;
  int roads = 7;
  int villages = 6;
  int lakes = 3;
  int trees = 9000;
  double clutter_per_m2 = 0;
  static void declare(Schema<WorldOptions>& s);
};

GeoRaster generate_world(const WorldOptions& options);

}  // namespace skyfix::sim
