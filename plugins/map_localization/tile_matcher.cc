// tile_matcher: where is this frame on the map? A thin adapter over
// estimators/localization (TileMatcher, MapDatabase, map_store, draw).
#include <opencv2/imgcodecs.hpp>

#include <spdlog/spdlog.h>

#include <memory>
#include <mutex>

#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/core/msg/vision.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/estimators/localization/draw.h"
#include "skyfix/estimators/localization/map_store.h"
#include "skyfix/estimators/localization/tile_matcher.h"
#include "skyfix/sensors/sim/renderer.h"

namespace skyfix::map_localization {
namespace {

class TileMatcherNode final : public Node {
 public:
  struct Options : TileMatcherOptions {
    std::filesystem::path path;
    int tile_px = 512;
    double overlap = 0.5;
    int map_features = 2000;
    double prior_sigma_m = 0;
    std::filesystem::path draw_dir;
    static void declare(Schema<Options>& s) {
      s.param("path", &Options::path)
          .required()
          .doc("a tile database (skyfix db build), a GeoTIFF, or an aero-vloc map_metadata.txt; rasters are "
               "tiled in memory with the frames' feature kind on the first frame");
      s.param("tile_px", &Options::tile_px).range(64, 8192).unit("px").doc("raster maps: tile size");
      s.param("overlap", &Options::overlap).range(0, 0.95).doc("raster maps: tile overlap");
      s.param("map_features", &Options::map_features).range(10, 100000).doc("raster maps: features per tile");
      TileMatcherOptions::declare_fields(s);
      s.param("prior_sigma_m", &Options::prior_sigma_m)
          .range(0, 1e6)
          .unit("m")
          .doc("1-sigma of a prior without a covariance (0: use its covariance, or 25 m)");
      s.param("draw_dir", &Options::draw_dir).doc("write a match picture per frame here (query, tile, inlier lines)");
    }
  };
  static constexpr const char* kType = "tile_matcher";
  static void declare(ContractBuilder& c) {
    c.doc("localizes frames on a georeferenced map: global search, tracking, recovery")
        .description("Matches each frame's features against map tiles and reports the frame centre (or the nadir, "
                     "with attitude) in WGS84 and UTM, heading, altitude from scale (with focal_px), inliers, a "
                     "covariance, and ok/rejected/lost with the reason. See estimators/localization/tile_matcher.h.")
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
    if (is_map_database(o_.path)) open(load_map_store(o_.path, !o_.draw_dir.empty()));
  }

  void process(const InputSet& in, Outputs& out) override {
    const auto& f = in.get<msg::Features>(0);
    if (!matcher_) build_from_raster(f.extractor);
    std::optional<PositionPrior> prior;
    if (in.has(1)) {
      const auto& p = in.get<msg::PoseEstimate>(1);
      if (p.status == msg::FixStatus::kOk && std::isfinite(p.lat_deg)) {
        const auto u = geo::to_utm({p.lat_deg, p.lon_deg}, matcher_->database().utm_zone);
        double sigma = o_.prior_sigma_m;
        if (sigma <= 0) {
          const double tr = p.covariance_enu(0, 0) + p.covariance_enu(1, 1);
          sigma = std::isfinite(tr) ? std::sqrt(tr) : 25.0;
        }
        prior = PositionPrior{u.easting_m, u.northing_m, sigma};
      }
    }
    std::optional<Eigen::Vector2d> nadir;
    if (in.has(2) && o_.focal_px > 0) nadir = nadir_pixel(in.get<msg::Attitude>(2), f.image_size);
    LocalizeResult r = matcher_->localize(f, in.timestamp() * 1e-9, prior, nadir);
    r.pose.image = f.image.source;
    if (!o_.draw_dir.empty()) draw(f, r, in.timestamp());
    out.emit(0, Packet::make(in.timestamp(), std::move(r.pose)));
  }

 private:
  void open(MapDatabase db) {
    spdlog::info("{}: map {} ({} tiles, {} features, {})", name_, o_.path.string(), db.tiles.size(), db.feature_count(),
                 db.extractor);
    matcher_ = std::make_unique<TileMatcher>(std::make_shared<const MapDatabase>(std::move(db)), o_);
  }

  void build_from_raster(const std::string& extractor) {
    MapBuildOptions b;
    b.tile_px = o_.tile_px;
    b.overlap = o_.overlap;
    b.features.kind = extractor.rfind("sift", 0) == 0 ? "sift" : extractor;
    b.features.rootsift = extractor == "sift-root";
    b.features.n_features = o_.map_features;
    b.keep_images = !o_.draw_dir.empty();
    spdlog::info("{}: tiling {} ({} px tiles, {} features each)", name_, o_.path.string(), b.tile_px, b.features.n_features);
    open(build_map(load_map_rasters(o_.path), b));
  }

  // The nadir of a downward camera (sim::downward_camera_mount) with its principal point at
  // the frame centre.
  std::optional<Eigen::Vector2d> nadir_pixel(const msg::Attitude& a, cv::Size size) const {
    const Eigen::Vector2d c = frame_centre(size);
    return skyfix::nadir_pixel(a.q_world_body * sim::downward_camera_mount(), o_.focal_px, o_.focal_px, c.x(), c.y());
  }

  void draw(const msg::Features& f, const LocalizeResult& r, Timestamp t) {
    const cv::Mat pic = draw_localization(f.image.pixels, f, matcher_->database(), r);
    std::string stem = std::filesystem::path(f.image.source).stem().string();
    if (stem.empty()) stem = std::to_string(t);
    const auto file = o_.draw_dir / (stem + "_match.jpg");
    if (!cv::imwrite(file.string(), pic)) throw Error("cannot write match picture " + file.string());
  }

  Options o_;
  std::string name_;
  std::unique_ptr<TileMatcher> matcher_;
};

}  // namespace
}  // namespace skyfix::map_localization

SKYFIX_PLUGIN(map_localization, "0.1.0", "MIT", "map localization: tile matching with global search, tracking, recovery",
              skyfix::make_node_type<skyfix::map_localization::TileMatcherNode>())
