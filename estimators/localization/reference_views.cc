#include "skyfix/estimators/localization/reference_views.h"

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/core/config/config.h"
#include "skyfix/core/config/sections.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/core/graph/registry.h"

namespace skyfix {
namespace fs = std::filesystem;

void ReferenceViewOptions::declare(Schema<ReferenceViewOptions>& s) {
  s.param("view_px", &ReferenceViewOptions::view_px)
      .range(64, 16384)
      .unit("px")
      .doc("the longest side of a reference view; larger photos are downscaled to it (area averaging)");
  s.param("georeference", &ReferenceViewOptions::georeference)
      .choices({"ground", "eq2"})
      .doc(
          "ground: the homography through where the view's pixel rays meet the ground (tilt, heading and lens in "
          "it); eq2: the swarm paper's centre, heading and GSD (a nadir camera assumed)");
  s.param("features", &ReferenceViewOptions::features)
      .doc(
          "the feature stage: a node type that takes an Image and emits Features, with parameters (\"sift\", "
          "\"orb\", \"sift rootsift=true\", a plugin's type); frames must be matched with the same");
  s.param("n_features", &ReferenceViewOptions::n_features)
      .range(10, 100000)
      .doc("features per view, for types with an n_features parameter that `features` does not set");
  s.param("keep_images", &ReferenceViewOptions::keep_images).doc("store the view pixels (for match pictures)");
  s.param("map_sigma_m", &ReferenceViewOptions::map_sigma_m)
      .range(-1, 1000)
      .unit("m")
      .doc(
          "1-sigma absolute horizontal accuracy of the views' georeference (the mapping flight's GNSS: about 1-3 m "
          "for a single receiver, 0.05 m RTK), stored and added to every fix's covariance; -1: not stated");
  s.param("threads", &ReferenceViewOptions::threads).range(0, 256).doc("worker threads (0: all cores)");
}

namespace {

// The compass bearing of a camera's image-up direction (its -y axis) seen from above.
double up_bearing_deg(const CameraPose& pose) {
  const Eigen::Vector3d up = pose.q_world_camera * Eigen::Vector3d(0, -1, 0);
  return geo::wrap_360(std::atan2(up.x(), up.y()) * 180 / M_PI);
}

void require_views(const ReferenceViewPlan& plan) {
  if (plan.photos.empty())
    throw Error("no photo can be a reference view: " +
                (plan.dropped.empty() ? std::string("none given") : plan.dropped.front()));
}

}  // namespace

ReferenceViewPlan plan_reference_views(const PlacedPhotos& flight) {
  ReferenceViewPlan plan;
  for (std::size_t i = 0; i < flight.photos.size(); ++i) {
    const PlacedPhoto& p = flight.photos[i];
    std::string why = p.r.dropped;
    if (why.empty() && !p.r.positioned) why = "not placed";
    if (why.empty() && !p.footprint.valid) why = "no footprint on the ground: " + p.footprint.problem;
    if (why.empty() && p.r.heading_from.empty())
      why =
          "no attitude: no heading in the XMP or the track, and the yaw check found none in the images (a view "
          "needs its heading; give a track with attitude or course, or keep [camera] yaw_check_deg on)";
    if (why.empty() && !(std::isfinite(p.r.height_m) && p.r.height_m > 0))
      why = "no height above the ground under the camera";
    if (!why.empty()) {
      plan.dropped.push_back(p.r.name + ": " + why);
      continue;
    }
    if (plan.photos.empty()) {
      plan.utm_zone = geo::utm_zone({p.r.lat_deg, p.r.lon_deg});
      plan.north = p.r.lat_deg >= 0;
    }
    plan.photos.push_back(i);
  }
  return plan;
}

MapTile make_reference_view(const PlacedPhoto& p, const PlacedPhotos& flight, int zone, const ReferenceViewOptions& v,
                            const ImageFeaturesFn& extract, bool keep_image, double* affine_error_m,
                            ReferenceView* view) {
  const cv::Mat photo = cv::imread(p.file.string(), cv::IMREAD_COLOR);
  if (photo.empty()) throw Error(p.file.string() + ": cannot decode the image");
  const double s = std::min(1.0, double(v.view_px) / std::max(photo.cols, photo.rows));
  cv::Mat pixels = photo;
  if (s < 1) cv::resize(photo, pixels, cv::Size(), s, s, cv::INTER_AREA);
  // The camera model is that of the photo as read (its size); a view pixel u is photo pixel
  // (u + 0.5) / s - 0.5 (pixel centres).
  const double sx = double(pixels.cols) / photo.cols, sy = double(pixels.rows) / photo.rows;
  auto utm = [&](const Eigen::Vector3d& world) {
    const geo::LatLonAlt g = flight.frame.reverse(world);
    const geo::UtmCoord u = geo::to_utm({g.lat_deg, g.lon_deg}, zone);
    return Eigen::Vector2d(u.easting_m, u.northing_m);
  };
  // Where the rays of a 5 x 5 grid of view pixels meet the ground.
  Eigen::Matrix<double, 25, 3> A;
  Eigen::Matrix<double, 25, 2> B;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      const Eigen::Vector2d q(-0.5 + pixels.cols * j / 4.0, -0.5 + pixels.rows * i / 4.0);
      const Eigen::Vector2d photo_px((q.x() + 0.5) / sx - 0.5, (q.y() + 0.5) / sy - 0.5);
      std::string problem;
      const auto g = ground_point(*p.camera, p.pose, flight.ground, photo_px, &problem);
      if (!g) throw Error(p.file.string() + ": a view ray does not meet the ground: " + problem);
      A.row(i * 5 + j) << q.x(), q.y(), 1;
      B.row(i * 5 + j) = utm(*g).transpose();
    }
  MapTile m;
  m.rect = cv::Rect(0, 0, pixels.cols, pixels.rows);
  const double heading = up_bearing_deg(p.pose);
  const Eigen::Vector2d centre_px((pixels.cols - 1) / 2.0, (pixels.rows - 1) / 2.0);
  const double gsd_eq2 = p.r.height_m / (p.camera->fx() * sx);
  if (v.georeference == "eq2") {
    // Eq. 2: centre below the camera, up at the heading (a grid bearing in UTM), GSD = H / f.
    const double gamma = geo::grid_convergence_deg({p.r.lat_deg, p.r.lon_deg}, zone);
    const double t = (heading - gamma) * M_PI / 180;
    const Eigen::Vector2d c = utm(p.pose.p_world);
    Eigen::Matrix2d R;  // view (dx right, dy down) -> (east, north)
    R << std::cos(t), -std::sin(t), -std::sin(t), -std::cos(t);
    m.px_to_utm.leftCols<2>() = gsd_eq2 * R;
    m.px_to_utm.col(2) = c - gsd_eq2 * R * centre_px;
  } else {
    // The homography through the 25 ground points (least squares, about their centroid so
    // that UTM's millions of metres do not swamp the fit): exact for flat ground and a
    // distortion-free lens, whatever the tilt.
    const Eigen::Vector2d mean = B.colwise().mean().transpose();
    std::vector<cv::Point2d> from, to;
    for (int k = 0; k < 25; ++k) {
      from.emplace_back(A(k, 0), A(k, 1));
      to.emplace_back(B(k, 0) - mean.x(), B(k, 1) - mean.y());
    }
    const cv::Mat h = cv::findHomography(from, to, 0);
    if (h.empty()) throw Error(p.file.string() + ": no homography through the view's ground points");
    Eigen::Matrix3d H, T = Eigen::Matrix3d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) H(r, c) = h.at<double>(r, c);
    T.topRightCorner<2, 1>() = mean;
    m.set_projective(T * H);
  }
  if (affine_error_m) {
    double worst = 0;
    for (int k = 0; k < 25; ++k)
      worst = std::max(worst, (m.utm_of(A.row(k).head<2>().transpose()) - B.row(k).transpose()).norm());
    *affine_error_m = worst;
  }
  m.gsd_m = std::sqrt(std::abs(m.px_to_utm.leftCols<2>().determinant()));  // at the view centre
  m.update_bounds();
  m.features = extract(pixels, cv::Mat());
  if (keep_image) m.image = pixels;
  m.ground_alt_m = p.r.alt_m - p.r.height_m;
  if (view)
    *view =
        ReferenceView{p.r.name, p.r.lat_deg, p.r.lon_deg, p.r.alt_m, heading, p.r.height_m, m.gsd_m, v.georeference};
  return m;
}

MapBuildPlan reference_view_build_plan(const PlacedPhotos& flight, const MapBuildOptions& o,
                                       const ReferenceViewOptions& v) {
  const auto plan = std::make_shared<const ReferenceViewPlan>(plan_reference_views(flight));
  require_views(*plan);
  MapBuildPlan store;
  store.kind = "views";
  store.settings = feature_settings(o);
  store.settings["tile_px"] = std::to_string(v.view_px);
  store.settings["overlap"] = "0";
  store.settings["georeference"] = v.georeference;
  std::string src;
  for (const std::size_t i : plan->photos) {
    const PlacedPhoto& p = flight.photos[i];
    src +=
        (src.empty() ? "" : ";") + p.r.name + ":" + std::to_string(p.size.width) + "x" + std::to_string(p.size.height);
    const double s = std::min(1.0, double(v.view_px) / std::max(p.size.width, p.size.height));
    store.sources.push_back(
        {p.r.name, static_cast<int>(std::lround(p.size.width * s)), static_cast<int>(std::lround(p.size.height * s))});
  }
  store.settings["sources"] = src;
  store.utm_zone = plan->utm_zone;
  store.north = plan->north;
  store.tiles = static_cast<int>(plan->photos.size());
  const bool keep = o.keep_images;
  store.make = [&flight, plan, v, keep](int id, const ImageFeaturesFn& ex, double* err, ReferenceView* view) {
    MapTile t = make_reference_view(flight.photos[plan->photos[id]], flight, plan->utm_zone, v, ex, keep, err, view);
    t.source = id;
    return t;
  };
  return store;
}

MapDatabase build_reference_views(const PlacedPhotos& flight, const MapBuildOptions& o, const ReferenceViewOptions& v,
                                  const std::function<void(int, int)>& progress) {
  return build_map(reference_view_build_plan(flight, o, v), o, progress);
}

MapStoreBuildReport build_reference_view_store(const PlacedPhotos& flight, const MapBuildOptions& o,
                                               const ReferenceViewOptions& v, const std::filesystem::path& out,
                                               bool force, const std::function<void(int, int)>& progress) {
  MapStoreWrite w;
  w.force = force;
  w.progress = progress;
  return write_map_store(reference_view_build_plan(flight, o, v), o, out, w);
}

void DbPrepareOutputOptions::declare(Schema<DbPrepareOutputOptions>& s) {
  s.param("path", &DbPrepareOutputOptions::path)
      .doc("the database file (relative to the config file); an interrupted run resumes it");
  s.param("force", &DbPrepareOutputOptions::force).doc("replace a database written with other settings");
}

namespace {
const std::vector<std::string> kDbPrepareSections = {"photos",    "track", "camera", "ground",
                                                     "selection", "views", "output"};
}

DbPrepareOptions load_db_prepare(const std::filesystem::path& file, const std::vector<std::string>& overrides,
                                 Diagnostics& d) {
  DbPrepareOptions o;
  std::map<std::string, SourceLocation> where;
  auto all = load_sections(file, "db-prepare", kDbPrepareSections, overrides, d, &where);
  if (!all["selection"].count("target_overlap"))
    all["selection"]["target_overlap"] = ConfiguredParam{kReferenceViewOverlap, {"db prepare default"}, {}};
  bind_placement_sections(all, where, o.placement, d);
  bind_section(all, where, "views", o.views, d);
  bind_section(all, where, "output", o.output, d);
  return o;
}

std::vector<std::pair<std::string, std::vector<ParamSpec>>> db_prepare_schema() {
  auto s = placement_schema();
  for (auto& [section, specs] : s)
    if (section == "selection")
      for (ParamSpec& p : specs)
        if (p.name == "target_overlap") p.default_value = kReferenceViewOverlap;
  s.push_back({"views", Schema<ReferenceViewOptions>::get().specs()});
  s.push_back({"output", Schema<DbPrepareOutputOptions>::get().specs()});
  return s;
}

std::string DbPrepareReport::json() const {
  std::string d;
  for (const std::string& s : dropped) d += (d.empty() ? "\"" : ", \"") + json_escape(s) + "\"";
  return "{\"file\": \"" + json_escape(file.string()) + "\", \"photos\": " + std::to_string(photos) +
         ", \"views\": " + std::to_string(store.tiles) + ", \"reused\": " + std::to_string(store.reused) +
         ", \"features\": " + std::to_string(store.features) + ", \"dropped\": [" + d + "]}";
}

DbPrepareReport run_db_prepare(const DbPrepareOptions& o,
                               const std::function<void(int, int, const std::string&)>& progress) {
  MapBuildOptions b;
  b.keep_images = o.views.keep_images;
  b.threads = o.views.threads;
  b.map_sigma_m = o.views.map_sigma_m >= 0 ? o.views.map_sigma_m : NAN;
  // The feature stage first: a typo fails before any photo is read.
  const SourceLocation where{"[views] features"};
  const StageSpec spec = StageSpec::parse(o.views.features, where);
  FeatureStage stage(NodeRegistry::global(), spec, "[views] features", where);
  if (stage.has_param("n_features") && !spec.params.count("n_features"))
    stage = stage.with("n_features", std::int64_t{o.views.n_features});
  b.stage = std::make_shared<const FeatureStage>(stage);
  if (fs::exists(o.output.path) && fs::is_directory(o.output.path))
    throw Error("[output] path '" + o.output.path.string() + "' is a folder; give the database file to write");
  const PlacedPhotos flight = place_photos(o.placement, progress);
  DbPrepareReport r;
  r.file = o.output.path;
  r.photos = static_cast<int>(flight.photos.size());
  r.dropped = plan_reference_views(flight).dropped;
  if (!o.output.path.parent_path().empty()) fs::create_directories(o.output.path.parent_path());
  r.store = build_reference_view_store(flight, b, o.views, o.output.path, o.output.force, [&](int done, int total) {
    if (progress) progress(done, total, "views");
  });
  return r;
}

}  // namespace skyfix
