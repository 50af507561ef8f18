// Tile database files: a map in SQLite, built once, resumable, spatially indexed, and opened
// without being loaded (docs/maps.md).
//
//   skyfix db build --map m.tif --tile 512 --overlap 0.5 --features sift --out map.db
//   auto map = MapStore::open("map.db");   // reads the header only; tiles through a 256 MB cache
//   auto t = map->tile(17);                                    // one row, decoded, cached
//
// Tables (format 2):
//   meta(key, value)        format, utm_zone, north, extractor, the build settings, complete,
//                           largest_tile_bytes, global_index (its settings)
//   sources(id, name, width, height)
//   tiles(id, source, x, y, w, h, affine, gsd_m, extractor, n_features, keypoints,
//         desc_type, desc_cols, descriptors, image, data_cells, desc_scale)
//                           affine: 6 float64 (row-major 2x3, tile px -> UTM E, N), or 9
//                           (row-major 3x3 homography: a reference view's projective
//                           georeference, MapTile::px_to_utm_projective);
//                           keypoints: per feature 16 bytes (kPackedKeypointBytes): x, y as
//                           uint16 in 1/q px from -1 (q = floor(65535 / (max(w, h) + 2))), size
//                           as uint16 in 1/16 px, angle as uint16 in 360/65535 degrees (65535:
//                           none), response float32, octave int32;
//                           descriptors: rows x desc_cols uint8, each value x desc_scale (0: the
//                           bytes themselves) in the type desc_type (OpenCV type code): SIFT's
//                           are whole numbers 0..255, stored exactly; other float descriptors
//                           lose at most half a step of max / 255;
//                           image: JPEG of the tile pixels; data_cells: PNG (MapTile::data_cells)
//   tile_rtree              SQLite R*Tree (id, min_e, max_e, min_n, max_n) over tile extents
//   global_index(key, value)  'vocabulary': the vocabulary tree (Vocabulary::serialize)
//   global_words(id, words) per tile: its words, delta-coded varints (global_index.h)
//   views(id, name, lat_deg, lon_deg, alt_m, heading_deg, height_m, gsd_m, georeference)
//                           reference views only (meta kind = "views", `skyfix db prepare`)
// Format 1 files (28-byte keypoints, descriptors in their own type, no global index) are read
// too; `skyfix db index FILE` adds a global index to one.
//
// Every tile is committed on its own, so an interrupted build loses at most the tiles in
// flight; running the same command again resumes (the settings must match, or it is an
// Error that says how they differ). The global index is trained when the last tile is in.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "skyfix/estimators/localization/global_index.h"
#include "skyfix/estimators/localization/map_database.h"
#include "skyfix/estimators/localization/tile_map.h"

namespace skyfix {

constexpr int kPackedKeypointBytes = 16;

struct MapStoreBuildReport {
  int tiles = 0;
  int reused = 0;  // already in the file from an earlier, interrupted run
  std::size_t features = 0;
  double index_s = 0;  // training and writing the global index
};

// Progress of a long job: (what, done, total), e.g. ("tiles", 10, 961), ("global index: words", 3, 961).
using StoreProgress = std::function<void(const std::string& stage, int done, int total)>;

// How a database file is written.
struct MapStoreWrite {
  bool force = false;                        // replace a file built with other settings
  std::function<void(int, int)> progress;    // (tiles done, tiles), reused tiles counted as done
  GlobalIndexOptions index;                  // the global index trained at the end
  StoreProgress index_progress;
  // Part `shard` of `shards` (db build --shard K/N): the tiles with ids in
  // [shard * tiles / shards, (shard + 1) * tiles / shards), and no global index. The parts are
  // joined by merge_map_stores, which trains it. 1 part: the whole map.
  int shard = 0, shards = 1;
};

// "K/N" (db build --shard, a part's `shard` meta value): part K of N, 0 <= K < N. Nothing when
// the text is not one.
std::optional<std::pair<int, int>> parse_shard(const std::string& text);
std::string shard_text(int k, int n);

// Writes (or resumes) `out` from `plan`, tiles extracted in parallel, each committed on its own,
// then its global index.
MapStoreBuildReport write_map_store(const MapBuildPlan& plan, const MapBuildOptions& o, const std::filesystem::path& out,
                                    const MapStoreWrite& w = {});

// Builds (or resumes) `out` from map rasters.
MapStoreBuildReport build_map_store(const std::vector<NamedRaster>& rasters, const MapBuildOptions& o,
                                    const std::filesystem::path& out, const MapStoreWrite& w = {});

// Joins the parts of a sharded build (every part 0..N-1 of the same N, complete, built with the
// same settings and sources) into `out`, then trains its global index. Throws Error naming a
// missing, repeated or unfinished part, or the first setting two parts disagree on; nothing
// is left at `out` then. `force` replaces an existing `out`.
MapStoreBuildReport merge_map_stores(const std::vector<std::filesystem::path>& parts, const std::filesystem::path& out,
                                     bool force = false, const GlobalIndexOptions& index = {},
                                     const StoreProgress& progress = nullptr);

// (Re)trains the global index of a complete database in place (`skyfix db index`); a format 1
// file keeps its tiles as they are. Returns the seconds it took.
double index_map_store(const std::filesystem::path& file, const GlobalIndexOptions& o = {},
                       const StoreProgress& progress = nullptr);

struct MapStoreOptions {
  double cache_mb = 256;  // decoded tiles kept in memory, least recently used evicted first
  bool images = false;    // tile() carries the pixels too (else tile_image reads them when asked)
};

// A tile database opened for reading: the header, the sources and the settings are read at
// open; a tile's row when it is asked for, through an LRU cache under o.cache_mb; the global
// codes at the first global search. Thread-safe.
class MapStore final : public TileMap {
 public:
  // Throws Error for a file that is not a tile database, a newer format, an unfinished build,
  // or a cache budget below the largest tile (naming both sizes).
  static std::shared_ptr<MapStore> open(const std::filesystem::path& file, const MapStoreOptions& o = {});
  ~MapStore() override;

  const MapInfo& info() const override;
  int size() const override;
  std::shared_ptr<const MapTile> tile(int id) const override;
  std::vector<int> tiles_near(const Eigen::Vector2d& utm, double radius_m) const override;
  const GlobalIndex* global_index() const override;
  bool has_images() const override;
  cv::Mat tile_image(int id) const override;

  const std::filesystem::path& file() const;
  int format() const;
  // The largest decoded tile in bytes, as the build recorded it (0: not recorded).
  std::size_t largest_tile_bytes() const;
  struct CacheStats {
    long long reads = 0, hits = 0, evictions = 0;
    std::size_t bytes = 0, budget = 0;
  };
  CacheStats cache_stats() const;
  // Tile `id`'s place without its features or pixels: source, rect, georeference, bounds.
  MapTile tile_header(int id) const;

 private:
  struct Impl;
  explicit MapStore(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The bytes a decoded tile holds in memory (keypoints, descriptors, pixels, cells).
std::size_t tile_memory_bytes(const MapTile& t);

// Reads every tile of a complete database into memory (small maps, tests, tools).
MapDatabase load_map_store(const std::filesystem::path& file, bool with_images = true);

// Tile ids whose extent intersects the UTM box [min_e, max_e] x [min_n, max_n], from the
// R*Tree (no tile is loaded).
std::vector<int> query_map_store(const std::filesystem::path& file, double min_e, double min_n, double max_e,
                                 double max_n);

// One line per fact: tiles, features, zone, extractor, settings, completeness, sizes.
std::string describe_map_store(const std::filesystem::path& file);

// The median ground resolution (metres per tile pixel) of a database's tiles, without loading them.
double map_store_ground_resolution_m(const std::filesystem::path& file);

}  // namespace skyfix
