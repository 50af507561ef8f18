// Elevation models: a GeoTIFF (or any raster GDAL reads) of ground heights, sampled by
// latitude and longitude.
//
//   Dem dem = Dem::load("dsm.tif", 0.0);        // offset added to every height
//   std::optional<double> h = dem.height({41.035, -83.305});   // nullopt: not covered
//
// Band 1, as metres; its NoData value is honoured. Heights are interpolated bilinearly
// between the four surrounding posts; a point whose posts include NoData, or outside the
// raster, is not covered. `offset_m` brings the DEM's vertical datum to the track's (a DEM is
// usually orthometric, GNSS heights ellipsoidal: offset = geoid undulation N).
#pragma once

#include <filesystem>
#include <optional>

#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix {

class Dem {
 public:
  static Dem load(const std::filesystem::path& file, double offset_m = 0);
  // A DEM from a CV_64F height grid (tests).
  Dem(GeoRaster heights, double offset_m) : r_(std::move(heights)), offset_(offset_m) {}
  std::optional<double> height(const geo::LatLon& p) const;
  const GeoRaster& raster() const { return r_; }

 private:
  GeoRaster r_;  // CV_64F heights, mask = valid
  double offset_;
};

}  // namespace skyfix
