// Tile database files: a MapDatabase in SQLite, built once, resumable, spatially indexed.
//
//   skyfix db build --map m.tif --tile 512 --overlap 0.5 --features sift --out map.db
//
// Tables (format 1):
//   meta(key, value)        format, utm_zone, north, extractor, the build settings, complete
//   sources(id, name, width, height)
//   tiles(id, source, x, y, w, h, affine, gsd_m, extractor, n_features, keypoints,
//         desc_type, desc_cols, descriptors, image)
//                           affine: 6 float64 (row-major 2x3, tile px -> UTM E, N), or 9
//                           (row-major 3x3 homography: a reference view's projective
//                           georeference, MapTile::px_to_utm_projective);
//                           keypoints: per feature 5 float32 (x, y, size, angle, response)
//                           + 2 int32 (octave, class_id); descriptors: rows x desc_cols of
//                           desc_type (OpenCV type code); image: JPEG of the tile pixels
//   tile_rtree              SQLite R*Tree (id, min_e, max_e, min_n, max_n) over tile extents
//   views(id, name, lat_deg, lon_deg, alt_m, heading_deg, height_m, gsd_m, georeference)
//                           reference views only (meta kind = "views", `skyfix db prepare`):
//                           per tile, the photo it came from and that photo's georeference
//
// Every tile is committed on its own, so an interrupted build loses at most the tiles in
// flight; running the same command again resumes (the settings must match, or it is an
// Error that says how they differ).
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "skyfix/estimators/localization/map_database.h"

namespace skyfix {

struct MapStoreBuildReport {
  int tiles = 0;
  int reused = 0;  // already in the file from an earlier, interrupted run
  std::size_t features = 0;
};

// Writes (or resumes) `out` from `plan`, tiles extracted in parallel, each committed on its own.
MapStoreBuildReport write_map_store(const MapBuildPlan& plan, const MapBuildOptions& o, const std::filesystem::path& out,
                                    bool force = false, const std::function<void(int, int)>& progress = nullptr);

// Builds (or resumes) `out` from map rasters. `force` replaces a file built with other settings.
// `progress(done, total)` counts reused tiles as done.
MapStoreBuildReport build_map_store(const std::vector<NamedRaster>& rasters, const MapBuildOptions& o,
                                    const std::filesystem::path& out, bool force = false,
                                    const std::function<void(int, int)>& progress = nullptr);

// Loads a complete database. Throws Error for a file that is not one, a newer format, or an
// unfinished build (saying how many tiles are missing and how to resume).
MapDatabase load_map_store(const std::filesystem::path& file, bool with_images = true);

// Tile ids whose extent intersects the UTM box [min_e, max_e] x [min_n, max_n], from the
// R*Tree (no tile is loaded).
std::vector<int> query_map_store(const std::filesystem::path& file, double min_e, double min_n, double max_e,
                                 double max_n);

// One line per fact: tiles, features, zone, extractor, settings, completeness.
std::string describe_map_store(const std::filesystem::path& file);

// The median ground resolution (metres per tile pixel) of a database's tiles, without loading them.
double map_store_ground_resolution_m(const std::filesystem::path& file);

}  // namespace skyfix
