// The map a drone localizes against: georeferenced tiles with their features, built from
// one or more rasters in memory, or loaded from a tile database file (map_store.h).
//
//   MapBuildOptions o;                      // 512 px tiles, 50% overlap, SIFT
//   auto rasters = load_map_rasters("m_4709963_se_14_1_20180716.tif");
//   MapDatabase db = build_map(rasters, o);
//   db.tiles[3].utm_of({10, 20});           // UTM of a tile pixel
//
// Every tile carries an affine tile pixel -> UTM (E, N) transform in the database's one UTM
// zone (the zone of the first raster's centre; tiles of rasters in other zones or CRSs are
// projected into it, extended past its edge). It is fitted to the exact transform on a 5x5
// grid of the tile: exact for UTM rasters in that zone, and within `max_affine_error_m` (a few
// millimetres for a 500 m tile) for others; the build records the worst residual. With it the
// matcher needs no GDAL and a database file is self-contained.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "skyfix/core/msg/vision.h"
#include "skyfix/estimators/features/extractor.h"
#include "skyfix/estimators/features/feature_stage.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix {

struct MapBuildOptions {
  int tile_px = 512;
  double overlap = 0.5;
  FeatureOptions features;
  // A feature stage in place of `features`: any node type that emits Features (db build
  // --features TYPE, a raster map in tile_matcher: the frames' own stage). Null: `features`.
  std::shared_ptr<const FeatureStage> stage;
  bool keep_images = true;  // tile pixels kept (and stored) for drawing match pictures
  int threads = 0;          // 0: all cores
  // The map's absolute horizontal accuracy, 1-sigma, metres (NaN: not stated). Stored in a
  // database (`db build --map-sigma-m`); not a tiling setting, so a resumed build may change it.
  double map_sigma_m = NAN;
};

struct MapTile {
  int id = 0;
  int source = 0;   // index into MapDatabase::sources
  cv::Rect rect;    // in the source raster's pixels
  Eigen::Matrix<double, 2, 3> px_to_utm = Eigen::Matrix<double, 2, 3>::Zero();
  double gsd_m = 0;  // metres per tile pixel
  Eigen::AlignedBox2d bounds;  // UTM extent (E, N)
  // The ellipsoidal height of the ground the tile shows, when the map knows it: a reference
  // view's (its camera's altitude less its height above the ground). NaN for raster tiles.
  double ground_alt_m = std::numeric_limits<double>::quiet_NaN();
  msg::Features features;      // keypoints in tile pixels
  cv::Mat image;               // tile pixels; empty when not kept
  // Where the tile has data: the raster's alpha (an orthophoto's edge, a no-data corner), one
  // cell of kDataCellPx x kDataCellPx tile pixels each, 1 where at least half its pixels are
  // valid. Empty: all of the tile (a raster without alpha, a database built before it).
  cv::Mat data_cells;
  static constexpr int kDataCellPx = 8;
  // Whether the map has data at a point in tile pixels: off the source raster (`source`: its
  // size; empty: unknown) it has none; on the tile, as data_cells says; on the raster beyond
  // the tile, it is taken to have data (another tile's pixels).
  bool has_data(const cv::Point2f& tile_px, cv::Size source = {}) const;
  double data_area_px2() const;  // the area with data, tile px^2
  cv::Mat data_mask() const;     // CV_8U per tile pixel, nonzero where data_cells say data; empty: all
  void set_data_cells(const cv::Mat& valid_pixels);  // from a CV_8U mask of the tile (nonzero: valid)

  // A projective georeference (a reference view of a tilted photo, reference_views.h): tile px
  // -> UTM as a homography. When set, utm_of applies it, and px_to_utm is its affine at the
  // tile centre (set_projective).
  std::optional<Eigen::Matrix3d> px_to_utm_projective;

  Eigen::Vector2d utm_of(const Eigen::Vector2d& tile_px) const {
    if (px_to_utm_projective) {
      const Eigen::Vector3d h = *px_to_utm_projective * tile_px.homogeneous();
      return h.head<2>() / h.z();
    }
    return px_to_utm.leftCols<2>() * tile_px + px_to_utm.col(2);
  }
  // d(UTM) / d(tile px) at `tile_px`: metres per tile pixel, east and north.
  Eigen::Matrix2d utm_jacobian(const Eigen::Vector2d& tile_px) const;
  // Tile px -> UTM as one homogeneous 3 x 3 matrix (the projective georeference, or the affine).
  Eigen::Matrix3d px_to_utm_homography() const;
  // Sets the projective georeference and px_to_utm to its linearisation at the tile centre.
  void set_projective(const Eigen::Matrix3d& H);
  Eigen::Vector2d center_utm() const { return bounds.center(); }
  // Sets `bounds` from px_to_utm at the tile's outer corners (after a build or a load).
  void update_bounds();
};

// A reference view's own georeference (MapDatabase::views): the photo of a mapping flight it
// came from, where its camera was and where it looked (`skyfix db prepare`, reference_views.h).
struct ReferenceView {
  std::string name;                         // the photo's file name
  double lat_deg = 0, lon_deg = 0, alt_m = 0;  // camera centre, WGS84 (ellipsoidal)
  double heading_deg = 0;                   // compass bearing of the view's up direction
  double height_m = 0;                      // above the ground
  double gsd_m = 0;                         // metres per view pixel at the view centre
  std::string georeference;                 // "ground" or "eq2" (ReferenceViewOptions::georeference)
};

struct MapSource {
  std::string name;  // file name (for messages and match pictures)
  int width = 0, height = 0;
};

// What a map is, apart from its tiles: the header of an in-memory map and of a tile database
// opened from disk (map_store.h) alike.
struct MapInfo {
  int utm_zone = 0;
  bool north = true;
  std::string extractor;  // Features::extractor of every tile ("sift", "sift-root", "orb", "akaze")
  // What made the features, when a feature stage did (MapBuildOptions::stage; empty for
  // built-in FeatureOptions): its node type, every parameter, and the descriptor parameters
  // (FeatureStage::descriptor_params) that frames must share with the map.
  std::string feature_type, feature_params, descriptor_params;
  MapBuildOptions build;
  double max_affine_error_m = 0;
  double map_sigma_m = NAN;  // absolute horizontal accuracy, 1-sigma (db build --map-sigma-m); NaN: not stated
  std::vector<MapSource> sources;
  // "raster": tiles cut from map rasters (db build); "views": one tile per photo of a mapping
  // flight (db prepare), each with its ReferenceView in MapDatabase::views.
  std::string kind = "raster";
};

struct MapDatabase : MapInfo {
  std::vector<MapTile> tiles;
  std::vector<ReferenceView> views;  // kind "views": one per tile, same index

  // Tiles whose extent comes within `radius_m` of `utm` (E, N), nearest centre first.
  std::vector<int> tiles_near(const Eigen::Vector2d& utm, double radius_m) const;
  std::size_t feature_count() const;
};

// The tiles of `boxes` (id, UTM extent) whose extent comes within `radius_m` of `utm`, nearest
// centre first: MapDatabase::tiles_near and a tile database's R*Tree answer alike.
std::vector<int> nearest_tiles(const std::vector<std::pair<int, Eigen::AlignedBox2d>>& boxes, const Eigen::Vector2d& utm,
                               double radius_m);

struct NamedRaster {
  std::string name;
  GeoRaster raster;
};

// A GeoTIFF (any raster GDAL reads with a georeference: a VRT mosaic, COG, GeoPackage,
// MBTiles), a folder of them (each .tif, .tiff, .vrt, .gpkg, .mbtiles or .jp2 in it, by name,
// named FOLDER/FILE), or an aero-vloc map_metadata.txt (every image it lists, georeferenced
// by its corners). `windowed`: GDAL rasters are opened for windows (GeoRaster::open), so tiling
// reads a tile's pixels at a time, not the raster whole. Throws Error naming the file.
std::vector<NamedRaster> load_map_rasters(const std::filesystem::path& path, bool windowed = false);
// Several map files as one map (a multi-year or multi-source map: every tile of every file is
// searched and voted on). Source names must differ. Files in any CRS or UTM zone join the map
// in its zone, the first file's (map_utm_zone): a map may cross a zone boundary.
std::vector<NamedRaster> load_map_rasters(const std::vector<std::filesystem::path>& paths, bool windowed = false);

// The map's one UTM zone and hemisphere: those of the first raster's centre.
std::pair<int, bool> map_utm_zone(const std::vector<NamedRaster>& rasters);

// True when `path` names a tile database (an SQLite file) rather than a raster.
bool is_map_database(const std::filesystem::path& path);

// Runs fn(i) for i in [0, n) on `threads` worker threads (0: hardware concurrency); fn(i)
// The first exception thrown stops the loop and is rethrown.
void parallel_tiles(int n, int threads, const std::function<void(int)>& fn);

// One tile of a raster: its georeference and (unless `with_features` is false) its features.
MapTile make_map_tile(const NamedRaster& r, int source, const Tile& t, int zone, const ImageFeaturesFn& extract,
                      bool keep_image, double* affine_error_m = nullptr);

// Why frames whose features come from `type` with `descriptor_params` (FeatureStage) cannot be
// matched against `db`, in words with what to do; empty when they can, or when `db` does not
// record its stage (a build from FeatureOptions: only the extractor tags are compared).
std::string feature_mismatch(const MapInfo& db, const std::string& type, const std::string& descriptor_params);

// The extractor of a build: its stage's, or the built-in one of `features`. One per thread.
ImageFeaturesFn map_extractor(const MapBuildOptions& o);

// What a build makes, whatever the tiles come from (map rasters, or the photos of a mapping
// flight: reference_views.h): the sources, the tiles made on demand by id, and the settings a
// resumed file build must share with its file (map_store.h).
struct MapBuildPlan {
  std::string kind = "raster";  // meta kind: "raster" (db build) or "views" (db prepare)
  std::vector<MapSource> sources;
  std::map<std::string, std::string> settings;  // compared key by key on a resume
  int utm_zone = 0;
  bool north = true;
  int tiles = 0;
  // Tile `id` with its features (extract) and pixels (when kept); `affine_error_m` its worst
  // georeference residual; `view`, for reference views, the photo's georeference.
  std::function<MapTile(int id, const ImageFeaturesFn& extract, double* affine_error_m, ReferenceView* view)> make;
};

// The settings of `o`'s feature extraction and image keeping, as MapBuildPlan::settings.
std::map<std::string, std::string> feature_settings(const MapBuildOptions& o);

// The plan of tiling map rasters (o.tile_px at o.overlap). It refers to `rasters`, which must
// outlive it.
MapBuildPlan raster_build_plan(const std::vector<NamedRaster>& rasters, const MapBuildOptions& o);

// Every tile of a plan in memory, extracted in parallel; `progress(done, total)` as tiles finish.
MapDatabase build_map(const MapBuildPlan& plan, const MapBuildOptions& o,
                      const std::function<void(int, int)>& progress = nullptr);
// build_map of raster_build_plan.
MapDatabase build_map(const std::vector<NamedRaster>& rasters, const MapBuildOptions& o,
                      const std::function<void(int, int)>& progress = nullptr);

// The tile layout of a build, without features: (source, Tile) per tile id, in id order.
std::vector<std::pair<int, Tile>> map_tile_layout(const std::vector<NamedRaster>& rasters, const MapBuildOptions& o);

}  // namespace skyfix
