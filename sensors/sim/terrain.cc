#include "skyfix/sensors/sim/terrain.h"

#include <cmath>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/log.h"
#include "skyfix/sensors/sim/rng.h"

namespace skyfix::sim {

void TerrainOptions::declare(Schema<TerrainOptions>& s) {
  using T = TerrainOptions;
  s.param("kind", &T::kind)
      .choices({"flat", "hills", "dem"})
      .doc("the ground: flat (the plane at [map] ground_alt_m), hills (procedural relief), dem (a DEM GeoTIFF)");
  s.param("amplitude_m", &T::amplitude_m)
      .range(0, 4000)
      .unit("m")
      .doc("hills: heights span ground_alt_m +- this over the world (relief = 2 x amplitude)");
  s.param("wavelength_m", &T::wavelength_m).range(10, 1e6).unit("m").doc("hills: typical distance between hilltops");
  s.param("seed", &T::seed).min(0).doc("hills: names the relief");
  declare_dem_fields(s);
  s.param("post_m", &T::post_m).range(0.1, 1000).unit("m").doc("spacing of the DEM's posts (dem.tif)");
}

namespace {

void validate_kind(const TerrainOptions& o) {
  if (o.kind == "dem" && o.dem.empty()) throw Error("[terrain] kind = \"dem\" needs dem = FILE (a DEM GeoTIFF)");
  if (o.kind != "dem" && !o.dem.empty())
    throw Error("[terrain] dem is set but kind is \"" + o.kind + "\": set kind = \"dem\" to fly over it");
}

}  // namespace

std::shared_ptr<const Dem> make_terrain(const TerrainOptions& o, const GeoRaster& world, double ground_alt_m) {
  validate_kind(o);
  // Posts over the world's extent and one beyond, so every ray that meets the world meets the DEM.
  const Eigen::Vector2d tl = world.pixel_to_crs({-0.5, -0.5});
  const Eigen::Vector2d br = world.pixel_to_crs({world.width() - 0.5, world.height() - 0.5});
  const double post = o.post_m;
  const int cols = static_cast<int>(std::ceil(std::abs(br.x() - tl.x()) / post)) + 3;
  const int rows = static_cast<int>(std::ceil(std::abs(br.y() - tl.y()) / post)) + 3;
  const GeoRaster::GeoTransform gt{tl.x() - post, post, 0, tl.y() + post, 0, -post};
  cv::Mat h(rows, cols, CV_64F, cv::Scalar(ground_alt_m));
  const Eigen::Vector2d centre = world.pixel_to_crs({(world.width() - 1) / 2.0, (world.height() - 1) / 2.0});
  auto post_xy = [&](int x, int y) { return Eigen::Vector2d(gt[0] + (x + 0.5) * post, gt[3] - (y + 0.5) * post); };
  if (o.kind == "hills" && o.amplitude_m > 0) {
    Rng rng(static_cast<std::uint64_t>(o.seed) * 7919 + 17);
    struct Wave { Eigen::Vector2d k; double phase, weight; };
    std::vector<Wave> waves;
    for (int i = 0; i < 6; ++i) {
      const double lambda = o.wavelength_m * rng.uniform(0.6, 1.6), dir = rng.uniform(0, 2 * M_PI);
      waves.push_back({Eigen::Vector2d(std::cos(dir), std::sin(dir)) * (2 * M_PI / lambda), rng.uniform(0, 2 * M_PI),
                       rng.uniform(0.5, 1.0)});
    }
    double lo = INFINITY, hi = -INFINITY;
    for (int y = 0; y < rows; ++y)
      for (int x = 0; x < cols; ++x) {
        const Eigen::Vector2d p = post_xy(x, y) - centre;
        double v = 0;
        for (const auto& w : waves) v += w.weight * std::cos(w.k.dot(p) + w.phase);
        h.at<double>(y, x) = v;
        lo = std::min(lo, v), hi = std::max(hi, v);
      }
    for (int y = 0; y < rows; ++y)
      for (int x = 0; x < cols; ++x)
        h.at<double>(y, x) = ground_alt_m + o.amplitude_m * (2 * (h.at<double>(y, x) - lo) / (hi - lo) - 1);
  } else if (o.kind == "dem") {
    const Dem src = Dem::load(dem_spec_of(o));
    const GeoRaster grid(cv::Mat(rows, cols, CV_8U, cv::Scalar(0)), cv::Mat(), gt, world.crs_wkt());
    int holes = 0;
    for (int y = 0; y < rows; ++y)
      for (int x = 0; x < cols; ++x) {
        const auto v = src.height(grid.pixel_to_latlon({double(x), double(y)}));
        if (v) h.at<double>(y, x) = *v;
        else ++holes;
      }
    if (holes == rows * cols)
      throw Error("[terrain] DEM '" + o.dem.string() + "' does not cover the world: no height under it");
    if (holes)
      SKYFIX_LOG_WARN("[terrain] DEM '{}' has no height at {} of {} posts (outside it, or NoData): the ground plane "
                      "({} m) stands in there",
                      o.dem.string(), holes, rows * cols, ground_alt_m);
  }
  return std::make_shared<const Dem>(h, gt, world.crs_wkt(), o.dem_sigma_m);
}

}  // namespace skyfix::sim
