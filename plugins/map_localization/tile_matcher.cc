// tile_matcher: where is this frame on the map? A thin adapter over
// estimators/localization (TileMatcher, MapDatabase, map_store, draw). Over 250 lines: the
// map's three forms (a database, a raster tiled on the first frame, aero-vloc metadata), the
// declarations of the node's own options and the match pictures.
#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>

#include <algorithm>
#include <memory>
#include <mutex>

#include "skyfix/core/base/log.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/core/msg/vision.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/estimators/localization/draw.h"
#include "skyfix/estimators/localization/map_store.h"
#include "skyfix/estimators/localization/tile_matcher.h"
#include "skyfix/plugins/map_localization/map_localization_nodes.h"
#include "skyfix/sensors/camera/camera_model.h"

namespace skyfix::map_localization {
namespace {

class TileMatcherNode final : public Node {
 public:
  struct Options : TileMatcherOptions {
    std::filesystem::path path;
    int tile_px = 0;
    double overlap = 0.5;
    int map_features = 2000;
    std::string extractor, matcher_stage, filter_stage;
    double prior_sigma_m = 0;
    double cache_mb = 256;
    std::filesystem::path draw_dir;
    // The map opens: a tile database's header and tables, or a raster's georeference.
    void check_files(FileProblems& p) const {
      try {
        if (is_map_database(path)) {
          MapStoreOptions big;
          big.cache_mb = 1e12;
          const auto store = MapStore::open(path, big);
          if (store->largest_tile_bytes() > cache_mb * 1e6)
            p.add("cache_mb", fmt::format("{} MB holds less than the map's largest tile ({:.1f} MB); give at least {}",
                                          cache_mb, store->largest_tile_bytes() / 1e6,
                                          std::ceil(store->largest_tile_bytes() / 1e6)));
        }
        else if (path.extension() == ".txt") load_map_rasters(path);
        else if (const std::string why = GeoRaster::probe(path); !why.empty()) p.add("path", why);
      } catch (const Error& e) {
        p.add("path", e.what());
      }
      if (!dem.empty()) check_dem(p);
    }
    // The DEM opens with a datum, and covers a raster map (a database's extent is not read here).
    void check_dem(FileProblems& p) const {
      try {
        const Dem d = Dem::load(dem_spec_of(*this));
        if (is_map_database(path) || path.extension() == ".txt" || !GeoRaster::probe(path).empty()) return;
        const GeoRaster map = GeoRaster::open(path);
        double lat0 = 90, lat1 = -90, lon0 = 180, lon1 = -180;
        for (const Eigen::Vector2d& px : {Eigen::Vector2d(0, 0), Eigen::Vector2d(map.width() - 1, 0),
                                         Eigen::Vector2d(0, map.height() - 1), Eigen::Vector2d(map.width() - 1, map.height() - 1)}) {
          const geo::LatLon ll = map.pixel_to_latlon(px);
          lat0 = std::min(lat0, ll.lat_deg), lat1 = std::max(lat1, ll.lat_deg);
          lon0 = std::min(lon0, ll.lon_deg), lon1 = std::max(lon1, ll.lon_deg);
        }
        const double c = d.coverage({lat0, lon0}, {lat1, lon1});
        if (c == 0)
          p.add("dem", "DEM '" + dem.string() + "' does not cover the map '" + path.filename().string() +
                           "' (no height over it): give the DEM of this area, or leave dem unset");
        else if (c < 0.98)
          SKYFIX_LOG_WARN("DEM '{}' covers {:.0f}% of the map '{}': fixes off it take their ground from the next "
                          "source (reference views, ground_alt_m, or none)",
                          dem.string(), 100 * c, path.filename().string());
      } catch (const Error& e) {
        p.add("dem", e.what());
      }
    }
    static void declare(Schema<Options>& s) {
      s.param("path", &Options::path).reads()
          .required()
          .doc("a tile database (skyfix db build), a GeoTIFF, or an aero-vloc map_metadata.txt; rasters are "
               "tiled in memory (see tile_px)");
      s.param("tile_px", &Options::tile_px)
          .range(0, 8192)
          .unit("px")
          .doc("raster maps: tile size. 0: sized from the first frame's ground footprint (twice its longer side "
               "in map pixels, 256-2048; 1024 when its scale is unknown), tiled when that frame arrives; > 0: "
               "tiled in open(), before any frame (realtime runs), with `extractor`");
      s.param("overlap", &Options::overlap).range(0, 0.95).doc("raster maps: tile overlap");
      s.param("map_features", &Options::map_features)
          .range(10, 100000)
          .doc("raster maps: features per 512 x 512 px of tile (scaled with the tile's area)");
      s.param("extractor", &Options::extractor)
          .doc("raster maps: the feature stage that tiles the map, as stage text (\"sift rootsift=true\", any node "
               "type that emits Features). Empty (the default): the type and parameters of the node feeding "
               "`features`, so map and frames always match; n_features is then map_features");
      TileMatcherOptions::declare_fields(s);
      s.param("matcher_stage", &Options::matcher_stage)
          .doc("a node type in place of the built-in `matcher`, as stage text (\"matcher ratio=0.8\", a plugin's): "
               "two Features in (frame, map tile), Matches out. Empty: the built-in");
      s.param("filter_stage", &Options::filter_stage)
          .doc("a node type in place of the built-in `filter`, as stage text (\"ransac method=usac_magsac\", a "
               "plugin's): Matches in, Matches (inlier mask) and a Homography out. Empty: the built-in");
      s.param("prior_sigma_m", &Options::prior_sigma_m)
          .range(0, 1e6)
          .unit("m")
          .doc("1-sigma of a prior without a covariance (0: use its covariance, or 25 m)");
      s.param("cache_mb", &Options::cache_mb)
          .range(1, 1e6)
          .unit("MB")
          .doc("tile databases: the decoded tiles kept in memory (least recently used evicted first); the map is "
               "opened, not loaded, so this bounds its memory whatever its size. Must hold the largest tile");
      s.param("draw_dir", &Options::draw_dir).writes_dir().doc("write a match picture per frame here (query, tile, inlier lines)");
    }
  };
  static constexpr const char* kType = "tile_matcher";
  static void declare(ContractBuilder& c) {
    c.doc("localizes frames on a georeferenced map: global search, tracking, recovery")
        .description("Matches each frame's features against map tiles and reports the frame centre (or the nadir, "
                     "with attitude) in WGS84 and UTM, heading, altitude from scale and pitch and roll from the "
                     "homography (with focal_px), inliers, a covariance, and ok/rejected/lost with the reason. See "
                     "estimators/localization/tile_matcher.h.")
        .input<msg::Features>("features", InputPolicy::kAny, "features of each frame (the frame attached, for pictures)")
        .input<msg::PoseEstimate>("prior", InputPolicy::kLatest, "a position prior for tracking (fusion, GNSS)", true)
        .input<msg::Attitude>("attitude", InputPolicy::kInterpolate,
                              "body attitude at the frame time: reports the nadir instead of the frame centre "
                              "(downward camera, needs focal_px)",
                              true)
        .output<msg::PoseEstimate>("fix", "one estimate per frame, at the frame's timestamp");
  }

  TileMatcherNode(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {
    if (!std::filesystem::exists(o_.path))
      throw Error("map '" + o_.path.string() + "' does not exist; set `path` to a tile database or a raster");
    if (!o_.draw_dir.empty()) std::filesystem::create_directories(o_.draw_dir);
    // The frames' feature stage: the node feeding `features`, when it is one (not a link).
    const auto* up = ctx.upstream_of("features");
    if (ctx.registry && up && up->params) {
      try {
        frames_stage_ = std::make_shared<const FeatureStage>(*ctx.registry, StageSpec{up->type, *up->params});
        frames_node_ = up->node;
      } catch (const ConfigError&) {
        // not a feature stage (a relay, a link source): the extractor tags are still compared
      }
    }
    const NodeRegistry& reg = ctx.registry ? *ctx.registry : NodeRegistry::global();
    if (!o_.matcher_stage.empty())
      stages_.match = MatcherStage(reg, StageSpec::parse(o_.matcher_stage), "tile_matcher `matcher_stage`").make();
    if (!o_.filter_stage.empty())
      stages_.filter = FilterStage(reg, StageSpec::parse(o_.filter_stage), "tile_matcher `filter_stage`").make();
    if (!o_.extractor.empty()) {
      const std::string text = o_.extractor == "sift-root" ? "sift rootsift=true" : o_.extractor;
      map_stage_ = std::make_shared<const FeatureStage>(reg, StageSpec::parse(text), "tile_matcher `extractor`");
    } else {
      map_stage_ = frames_stage_;
    }
  }

  // Expensive set-up before the sources start: the database and its retrieval index, or a
  // raster's tiles when their size is given.
  void open() override {
    if (is_map_database(o_.path)) {
      MapStoreOptions so;
      so.cache_mb = o_.cache_mb;
      auto store = MapStore::open(o_.path, so);
      if (frames_stage_)
        if (const std::string why =
                feature_mismatch(store->info(), frames_stage_->type(), frames_stage_->descriptor_params());
            !why.empty())
          throw Error("map " + o_.path.string() + " and the frames of node '" + frames_node_ + "': " + why);
      use(std::move(store));
    } else if (o_.tile_px > 0) {
      build_from_raster("sift", nullptr);  // the kind when the frames' stage is unknown, as before
    }
  }

  void process(const InputSet& in, Outputs& out) override {
    const auto& f = in.get<msg::Features>(0);
    if (!matcher_) build_from_raster(f.extractor, &f);
    std::optional<PositionPrior> prior;
    if (in.has(1)) {
      const auto& p = in.get<msg::PoseEstimate>(1);
      if (p.status == msg::FixStatus::kOk && std::isfinite(p.lat_deg)) {
        const auto u = geo::to_utm({p.lat_deg, p.lon_deg}, matcher_->map().info().utm_zone);
        double sigma = o_.prior_sigma_m;
        if (sigma <= 0) {
          const double tr = p.covariance_enu(0, 0) + p.covariance_enu(1, 1);
          sigma = std::isfinite(tr) ? std::sqrt(tr) : 25.0;
        }
        prior = PositionPrior{u.easting_m, u.northing_m, sigma};
      }
    }
    std::optional<Eigen::Vector2d> nadir;
    const double focal = f.image.focal_px > 0 ? f.image.focal_px : o_.focal_px;
    if (in.has(2) && focal > 0) nadir = nadir_pixel(in.get<msg::Attitude>(2), f.image_size, focal);
    LocalizeResult r = matcher_->localize(f, in.timestamp() * 1e-9, prior, nadir);
    r.pose.image = f.image.source;
    SKYFIX_LOG_DEBUG("{}: {}: {} ({}) tile {} scale {} inliers {} log10 NFA {:.1f} {}", name_, f.image.source,
                     msg::to_string(r.pose.status), r.search, r.tile, r.scale, r.pose.inliers, r.log10_nfa, r.pose.reason);
    if (!o_.draw_dir.empty()) draw(f, r, in.timestamp());
    out.emit(0, Packet::make(in.timestamp(), std::move(r.pose)));
  }

 private:
  void use(std::shared_ptr<const TileMap> map) {
    if (o_.dense_check && !map->has_images())
      SKYFIX_LOG_INFO("{}: dense check off: the map {} keeps no tile images (a database built with --no-images); "
                      "models the matches alone leave in doubt are rejected", name_, o_.path.string());
    matcher_ = std::make_unique<TileMatcher>(map, o_, stages_);
    SKYFIX_LOG_INFO("{}: map {} ({} tiles, {}, global search by {}; map accuracy {} m 1-sigma in every fix)", name_,
                    o_.path.string(), map->size(), map->info().extractor, matcher_->ranking(), matcher_->map_sigma_m());
    if (matcher_->ranking() == "vote" && std::dynamic_pointer_cast<const MapStore>(map))
      SKYFIX_LOG_WARN("{}: {} has no global index: its global search holds every tile's descriptors in memory; add "
                      "one with `skyfix db index {}`", name_, o_.path.string(), o_.path.string());
  }

  // `first` (tile_px = 0): the first frame, whose footprint sizes the tiles. Tiles are made with
  // map_stage_, or (frames from outside the graph) the built-in kind `extractor` names.
  void build_from_raster(const std::string& extractor, const msg::Features* first) {
    auto rasters = load_map_rasters(o_.path);
    const int tile_px = first ? footprint_tile_px(*first, rasters.front().raster.gsd_m()) : o_.tile_px;
    MapBuildOptions b;
    b.tile_px = tile_px;
    b.overlap = o_.overlap;
    const int n_features = std::max(10, static_cast<int>(std::lround(o_.map_features * (tile_px / 512.0) * (tile_px / 512.0))));
    std::string stage_text;
    if (map_stage_) {
      // The frames' own stage (or `extractor`), with the map's feature count.
      b.stage = std::make_shared<const FeatureStage>(map_stage_->with("n_features", std::int64_t{n_features}));
      stage_text = b.stage->spec().str();
    } else {
      // Frames from outside the graph (a link): the built-in kind their tag names.
      if (extractor != "sift" && extractor != "sift-root" && extractor != "orb" && extractor != "akaze")
        throw Error("raster map " + o_.path.string() + ": the frames' features (" + extractor +
                    ") do not come from a feature node in this graph; set tile_matcher's `extractor` to the stage "
                    "that made them (e.g. \"" + extractor + "\"), or build a database with skyfix db build --features");
      b.features.kind = extractor.rfind("sift", 0) == 0 ? "sift" : extractor;
      b.features.rootsift = extractor == "sift-root";
      b.features.n_features = n_features;
      stage_text = extractor_name(b.features);
    }
    b.keep_images = !o_.draw_dir.empty() || o_.dense_check;  // match pictures; the dense check
    SKYFIX_LOG_INFO("{}: tiling {} ({} px tiles, {} features each: {})", name_, o_.path.string(), b.tile_px, n_features,
                 stage_text);
    use(in_memory_map(std::make_shared<const MapDatabase>(build_map(rasters, b))));
  }

  // tile_px = 0: tiles twice the frame's ground footprint (its longer side in map pixels), so
  // a frame fits whole inside a tile at any heading.
  int footprint_tile_px(const msg::Features& f, double map_gsd) const {
    if (!(f.image.gsd_m > 0) || !(map_gsd > 0)) return 1024;
    const double side = std::max(f.image_size.width, f.image_size.height) * f.image.gsd_m / map_gsd;
    const int px = static_cast<int>(std::ceil(2 * side / 64.0)) * 64;
    return std::clamp(px, 256, 2048);
  }

  // The nadir of a downward camera (downward_camera_mount, sensors/camera/camera_model.h) with its principal point at
  // the frame centre.
  std::optional<Eigen::Vector2d> nadir_pixel(const msg::Attitude& a, cv::Size size, double focal_px) const {
    const Eigen::Vector2d c = frame_centre(size);
    return skyfix::nadir_pixel(a.q_world_body * downward_camera_mount(), focal_px, focal_px, c.x(), c.y());
  }

  void draw(const msg::Features& f, const LocalizeResult& r, Timestamp t) {
    const cv::Mat pic = draw_localization(f.image.pixels, f, matcher_->map(), r);
    std::string stem = std::filesystem::path(f.image.source).stem().string();
    if (stem.empty()) stem = std::to_string(t);
    const auto file = o_.draw_dir / (stem + "_match.jpg");
    if (!cv::imwrite(file.string(), pic)) throw Error("cannot write match picture " + file.string());
  }

  Options o_;
  std::string name_;
  std::unique_ptr<TileMatcher> matcher_;
  std::shared_ptr<const FeatureStage> frames_stage_, map_stage_;  // null: unknown (frames from a link)
  TileMatcherStages stages_;                                      // matcher_stage, filter_stage
  std::string frames_node_;
};

}  // namespace
}  // namespace skyfix::map_localization

SKYFIX_PLUGIN(map_localization, "0.1.0", "MIT",
              "map localization: frames at the map's scale, tile matching with global search, tracking, recovery",
              skyfix::make_node_type<skyfix::map_localization::TileMatcherNode>(),
              skyfix::map_localization::ground_scale_type())
