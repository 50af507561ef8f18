// Elevation models: a GeoTIFF (or any raster GDAL reads) of ground heights, the ground that a
// map is laid on. Every height out of a Dem is WGS84 ellipsoidal, the one vertical datum of
// skyfix (docs/localization.md, "Heights and datums").
//
//   Dem dem = Dem::load({"srtm.tif", "orthometric", 46.2});   // N = 46.2 m: geoid above ellipsoid
//   std::optional<double> h = dem.height({41.035, -83.305});   // nullopt: not covered (or NoData)
//   auto g = dem.intersect(origin_crs, ray);                   // where a ray meets the ground
//
// Band 1, as metres; its NoData value is honoured. Heights are interpolated bilinearly
// between the four surrounding posts; a point whose posts include NoData, or outside the
// raster, is not covered.
//
// The vertical datum (DemSpec::datum): "auto" reads it from the file (a compound or 3D CRS,
// or the SKYFIX_VERTICAL_DATUM metadata item the simulator writes) and refuses a file that
// states none, naming the settings that say it. "ellipsoidal" heights are used as they are;
// "orthometric" (mean sea level: SRTM, Copernicus DEM, most national DEMs) need the geoid's
// height above the ellipsoid there, `geoid_height_m` (N; no geoid model ships with Debian's
// GeographicLib, so it is given, e.g. from GeographicLib's GeoidEval or the DEM's metadata).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "skyfix/core/params/params.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix {

struct DemSpec {
  std::filesystem::path path;
  std::string datum = "auto";                                        // auto | ellipsoidal | orthometric
  double geoid_height_m = std::numeric_limits<double>::quiet_NaN();  // N, for orthometric heights
  double sigma_m = 5;                                                // 1-sigma of a height (SRTM: ~5 m)
};

class Dem {
 public:
  // Throws Error naming the file and what to set: no georeference, no vertical datum, an
  // orthometric DEM without geoid_height_m.
  static Dem load(const DemSpec& spec);
  // A DEM from a CV_64F grid of ellipsoidal heights (NaN: NoData) in `crs_wkt` (tests, the simulator).
  Dem(const cv::Mat& heights, const GeoRaster::GeoTransform& gt, const std::string& crs_wkt, double sigma_m = 0);

  // Ellipsoidal height of the ground at a point (nullopt: outside, or a NoData post).
  std::optional<double> height(const geo::LatLon& p) const;
  // The same at a point given in the DEM's own CRS (fast: no transformation).
  std::optional<double> height_crs(const Eigen::Vector2d& xy) const;
  // Where the ray origin + s dir (s > 0; x, y in the DEM's CRS, which must be metric, z
  // ellipsoidal) first meets the ground. nullopt when it misses the DEM or meets a hole.
  std::optional<Eigen::Vector3d> intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;
  // The share of `samples` x `samples` points over the lat/lon box that the DEM covers.
  double coverage(const geo::LatLon& south_west, const geo::LatLon& north_east, int samples = 21) const;

  // Writes a Float32 GeoTIFF (NoData -9999) stating its vertical datum (ellipsoidal).
  void save(const std::filesystem::path& file) const;

  const GeoRaster& raster() const { return r_; }
  double min_height() const { return min_; }
  double max_height() const { return max_; }
  double sigma_m() const { return sigma_; }
  // How the heights were brought to the ellipsoid, for logs ("ellipsoidal (stated in the file)").
  const std::string& datum_note() const { return note_; }

 private:
  Dem(GeoRaster heights, double offset_m, double sigma_m, std::string note);
  std::optional<double> height_px(const Eigen::Vector2d& px) const;  // bilinear at a raster pixel
  GeoRaster r_;  // CV_64F heights, mask = valid
  double offset_ = 0, sigma_ = 0, min_ = 0, max_ = 0;
  std::string note_;
};

// Where the ray origin + s dir (s > 0) first meets the ground z = height(x, y), for heights
// within [lo, hi]: marched `step` metres at a time horizontally, then refined by the secant
// rule. nullopt when it misses (off the ground's extent, a hole, above the horizon).
std::optional<Eigen::Vector3d> intersect_ground(const std::function<std::optional<double>(const Eigen::Vector2d&)>& height,
                                                const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double lo,
                                                double hi, double step);

// The DEM settings of a node or a command, declared once: `dem`, `dem_datum`,
// `dem_geoid_height_m`, `dem_sigma_m` on any options struct that has those fields.
template <class T>
void declare_dem_fields(Schema<T>& s) {
  s.template param<std::filesystem::path>("dem", &T::dem)
      .reads_file()
      .doc("elevation model of the ground (any GDAL raster: SRTM, Copernicus DEM, an ODM DSM, the simulator's "
           "dem.tif); empty: none");
  s.template param<std::string>("dem_datum", &T::dem_datum)
      .choices({"auto", "ellipsoidal", "orthometric"})
      .doc("the DEM's vertical datum: auto (as the file states it; a file that states none is refused), "
           "ellipsoidal (WGS84), orthometric (mean sea level; needs dem_geoid_height_m)");
  s.template param<double>("dem_geoid_height_m", &T::dem_geoid_height_m)
      .range(-120, 100)
      .unit("m")
      .doc("geoid height N above the WGS84 ellipsoid over the area, added to an orthometric DEM (NaN: not given)");
  s.template param<double>("dem_sigma_m", &T::dem_sigma_m)
      .range(0, 1000)
      .unit("m")
      .doc("1-sigma vertical accuracy of the DEM (SRTM and Copernicus: about 5 m; 0 for the simulator's exact "
           "dem.tif)");
}

template <class T>
DemSpec dem_spec_of(const T& o) {
  return DemSpec{o.dem, o.dem_datum, o.dem_geoid_height_m, o.dem_sigma_m};
}

}  // namespace skyfix
