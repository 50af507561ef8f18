// Reference views: the photos of a mapping flight as a map. A raster tile and a photo differ
// only in where their georeference comes from; each kept photo becomes one tile of the same
// tile database `skyfix db build` writes, with its features and a tile pixel -> UTM mapping,
// and TileMatcher localizes against it as against raster tiles (global search, tracking,
// recovery).
//
//   PlacedPhotos flight = place_photos(georef_options);       // photo_placement.h
//   ReferenceViewOptions v;                                    // 1024 px, georeference "ground"
//   build_reference_view_store(flight, MapBuildOptions{}, v, "ref.db");
//
// A view's georeference, per `georeference`:
//   ground  the homography (MapTile::px_to_utm_projective) through where the rays of a 5 x 5
//           grid of view pixels meet the ground: the camera's own tilt, heading and lens in
//           it. Exact for flat ground and a distortion-free lens; the worst residual of the
//           grid is the database's max_affine_error_m.
//   eq2     the swarm paper's equation 2: the view centre at the camera's (lat, lon), its up
//           direction at the camera heading theta, and GSD = height above ground / focal
//           length in view pixels, so a pixel offset (dx, dy) from the centre is
//           GSD * R(theta) * (dx, -dy) metres east and north. It assumes a nadir camera; its
//           residual against the ground projection (max_affine_error_m) is the tilt's
//           displacement.
// The selection (blur, flying height, overlap: GeorefSelectionOptions, a target overlap of
// 15-30% for a database) and the reasons for every drop come from place_photos.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/params/params.h"
#include "skyfix/estimators/georef/photo_placement.h"
#include "skyfix/estimators/localization/map_database.h"
#include "skyfix/estimators/localization/map_store.h"

namespace skyfix {

struct ReferenceViewOptions {
  int view_px = 1024;                   // the longest side of a view; larger photos are downscaled
  std::string georeference = "ground";  // ground | eq2
  std::string features = "sift";        // a feature stage: node type and parameters ("sift rootsift=true")
  int n_features = 2000;                // per view, for types with an n_features parameter (unless set)
  bool keep_images = true;              // view pixels stored (match pictures)
  double map_sigma_m = -1;              // the views' absolute horizontal accuracy, 1-sigma (< 0: not stated)
  int threads = 0;                      // 0: all cores
  static void declare(Schema<ReferenceViewOptions>& s);
};

// The kept photos of `flight` that can be views, in order; every other photo is in `dropped`
// as "name: reason" (not placed, dropped by the selection, or no footprint on the ground).
struct ReferenceViewPlan {
  std::vector<std::size_t> photos;  // indices into flight.photos
  std::vector<std::string> dropped;
  int utm_zone = 0;
  bool north = true;
};
ReferenceViewPlan plan_reference_views(const PlacedPhotos& flight);

// One view of photo `p`: its pixels downscaled to view_px, its georeference and features.
// Throws Error naming the photo when it cannot be decoded.
MapTile make_reference_view(const PlacedPhoto& p, const PlacedPhotos& flight, int zone, const ReferenceViewOptions& v,
                            const ImageFeaturesFn& extract, bool keep_image, double* affine_error_m = nullptr,
                            ReferenceView* view = nullptr);

// The build plan of the views (map_database.h), refers to `flight`, which must outlive it.
// Throws Error when no photo can be a view.
MapBuildPlan reference_view_build_plan(const PlacedPhotos& flight, const MapBuildOptions& o,
                                      const ReferenceViewOptions& v);

// Every view in memory (tests, small flights). Throws Error when no photo can be a view.
MapDatabase build_reference_views(const PlacedPhotos& flight, const MapBuildOptions& o, const ReferenceViewOptions& v,
                                  const std::function<void(int, int)>& progress = nullptr);

// Writes (or resumes) a tile database of kind "views" (map_store.h): the same file, tables and
// resume rules as `db build`, plus the views table. The settings a resume must share: the
// feature and view options and the kept photos (names and sizes).
MapStoreBuildReport build_reference_view_store(const PlacedPhotos& flight, const MapBuildOptions& o,
                                               const ReferenceViewOptions& v, const std::filesystem::path& out,
                                               bool force = false,
                                               const std::function<void(int, int)>& progress = nullptr);

// `skyfix db prepare`: a mapping flight's photos (or a `skyfix simulate` dataset) to a
// reference-view database. Config sections: photos, track, camera, ground, selection (as
// `skyfix georef` reads them; selection.target_overlap defaults to 0.25 here), views, output.
struct DbPrepareOutputOptions {
  std::filesystem::path path = "out/ref.db";
  bool force = false;
  static void declare(Schema<DbPrepareOutputOptions>& s);
};

struct DbPrepareOptions {
  GeorefOptions placement;  // photos, track, camera, ground, selection
  ReferenceViewOptions views;
  DbPrepareOutputOptions output;
};

// The target overlap of kept reference views unless the config sets one (15-30% is the
// swarm paper's range: every ground point in a view, few in two).
constexpr double kReferenceViewOverlap = 0.25;

// An empty `file`: the overrides alone (the command line's flags).
DbPrepareOptions load_db_prepare(const std::filesystem::path& file, const std::vector<std::string>& overrides,
                                 Diagnostics& diagnostics);
std::vector<std::pair<std::string, std::vector<ParamSpec>>> db_prepare_schema();

struct DbPrepareReport {
  std::filesystem::path file;
  int photos = 0;
  MapStoreBuildReport store;         // views written (store.tiles), resumed, features
  std::vector<std::string> dropped;  // "name: reason", every photo that is not a view
  std::string json() const;          // one JSON object
};

// Places and selects the photos, then writes the database. `progress(done, total, stage)`.
// The feature stage is built from the registry (load plugins first for a plugin's type).
DbPrepareReport run_db_prepare(const DbPrepareOptions& o,
                               const std::function<void(int, int, const std::string&)>& progress = nullptr);

}  // namespace skyfix
