#include "skyfix/estimators/localization/ground_scale.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/estimators/localization/map_database.h"
#include "skyfix/estimators/localization/map_store.h"

namespace skyfix {

GroundScale choose_ground_scale(cv::Size frame, double focal_px, double height_m, const GroundScaleOptions& o) {
  GroundScale g;
  const double longer = std::max(frame.width, frame.height);
  if (longer <= 0) return g;
  const bool known = std::isfinite(focal_px) && focal_px > 0 && std::isfinite(height_m) && height_m > 0;
  if (!known || o.map_gsd_m <= 0) {
    g.reason = o.map_gsd_m <= 0 ? "no map resolution" : focal_px > 0 ? "no height" : "no focal length";
    g.factor = std::min(1.0, o.max_size_px / longer);
    g.scale_levels = o.pyramid_levels > 1 ? o.pyramid_levels : 0;
    return g;
  }
  const double frame_gsd = height_m / focal_px;
  double k = frame_gsd * o.oversample / o.map_gsd_m;
  g.reason = fmt::format("{:.3g} m/px at {:.1f} m, map {:.3g} m/px", frame_gsd, height_m, o.map_gsd_m);
  if (k * longer < o.min_size_px) {
    k = o.min_size_px / longer;
    g.reason += fmt::format(" (held at min_size_px {})", o.min_size_px);
  }
  g.factor = std::min(1.0, k);
  g.gsd_m = frame_gsd / g.factor;
  return g;
}

double map_ground_resolution_m(const std::filesystem::path& map) {
  if (is_map_database(map)) return map_store_ground_resolution_m(map);
  const auto rasters = load_map_rasters(map);
  const double g = rasters.front().raster.gsd_m();
  if (!(g > 0)) throw Error(map.string() + ": the map's ground resolution is not known (no georeference?)");
  return g;
}

}  // namespace skyfix
