// Small generated worlds for tests: fast to make, textured enough to localize on.
//
//   const GeoRaster& w = testing::small_world();   // 512 m x 512 m at 0.5 m, made once
#pragma once

#include "skyfix/sensors/sim/world.h"

namespace skyfix::testing {

inline const GeoRaster& small_world() {
  static const GeoRaster w = [] {
    sim::WorldOptions o;
    o.size_px = 1024;
    o.fields = 12, o.roads = 2, o.villages = 2, o.lakes = 1, o.trees = 600;
    return sim::generate_world(o);
  }();
  return w;
}

}  // namespace skyfix::testing
