#include "skyfix/estimators/localization/map_database.h"

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <mutex>
#include <thread>
#include <set>
#include <sstream>
#include <tuple>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/image_folder.h"

namespace skyfix {
namespace {
// The files a --map folder contributes: rasters GDAL reads with a georeference.
const std::vector<std::string> kMapRasterExtensions{".tif", ".tiff", ".vrt", ".gpkg", ".mbtiles", ".jp2"};
}  // namespace

std::vector<int> nearest_tiles(const std::vector<std::pair<int, Eigen::AlignedBox2d>>& boxes, const Eigen::Vector2d& utm,
                               double radius_m) {
  std::vector<std::pair<double, int>> hits;
  for (const auto& [id, b] : boxes)
    if (b.exteriorDistance(utm) <= radius_m) hits.emplace_back((b.center() - utm).norm(), id);
  std::sort(hits.begin(), hits.end());
  std::vector<int> out;
  for (const auto& h : hits) out.push_back(h.second);
  return out;
}

std::vector<int> MapDatabase::tiles_near(const Eigen::Vector2d& utm, double radius_m) const {
  std::vector<std::pair<int, Eigen::AlignedBox2d>> boxes;
  for (const auto& t : tiles) boxes.emplace_back(t.id, t.bounds);
  return nearest_tiles(boxes, utm, radius_m);
}

Eigen::Matrix2d MapTile::utm_jacobian(const Eigen::Vector2d& tile_px) const {
  if (!px_to_utm_projective) return px_to_utm.leftCols<2>();
  const Eigen::Matrix3d& H = *px_to_utm_projective;
  const Eigen::Vector3d h = H * tile_px.homogeneous();
  // d(h.xy / h.z) = (H_xy,(0:2) * h.z - h.xy * H_z,(0:2)) / h.z^2
  return (H.topLeftCorner<2, 2>() * h.z() - h.head<2>() * H.block<1, 2>(2, 0)) / (h.z() * h.z());
}

Eigen::Matrix3d MapTile::px_to_utm_homography() const {
  if (px_to_utm_projective) return *px_to_utm_projective;
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  H.topRows<2>() = px_to_utm;
  return H;
}

void MapTile::set_projective(const Eigen::Matrix3d& H) {
  px_to_utm_projective = H;
  const Eigen::Vector2d c((rect.width - 1) / 2.0, (rect.height - 1) / 2.0);
  const Eigen::Matrix2d J = utm_jacobian(c);
  px_to_utm.leftCols<2>() = J;
  px_to_utm.col(2) = utm_of(c) - J * c;
}

bool MapTile::has_data(const cv::Point2f& p, cv::Size source) const {
  const cv::Point2f r = p + cv::Point2f(static_cast<float>(rect.x), static_cast<float>(rect.y));
  if (source.area() > 0 && !(r.x >= -0.5f && r.y >= -0.5f && r.x < source.width - 0.5f && r.y < source.height - 0.5f))
    return false;
  if (!(p.x >= -0.5f && p.y >= -0.5f && p.x < rect.width - 0.5f && p.y < rect.height - 0.5f)) return true;
  if (data_cells.empty()) return true;
  const int x = std::min(data_cells.cols - 1, static_cast<int>((p.x + 0.5f) / kDataCellPx));
  const int y = std::min(data_cells.rows - 1, static_cast<int>((p.y + 0.5f) / kDataCellPx));
  return data_cells.at<unsigned char>(y, x) != 0;
}

double MapTile::data_area_px2() const {
  if (data_cells.empty()) return double(rect.width) * rect.height;
  return std::min(double(rect.width) * rect.height,
                  double(cv::countNonZero(data_cells)) * kDataCellPx * kDataCellPx);
}

cv::Mat MapTile::data_mask() const {
  if (data_cells.empty()) return {};
  cv::Mat cells;  // one cell per kDataCellPx x kDataCellPx pixels, as has_data reads them
  cv::resize(data_cells, cells, cv::Size(data_cells.cols * kDataCellPx, data_cells.rows * kDataCellPx), 0, 0,
             cv::INTER_NEAREST);
  cv::Mat mask = cv::Mat::zeros(rect.height, rect.width, CV_8U);
  const cv::Rect common(0, 0, std::min(rect.width, cells.cols), std::min(rect.height, cells.rows));
  cells(common).copyTo(mask(common));
  return mask;
}

void MapTile::set_data_cells(const cv::Mat& valid) {
  data_cells.release();
  if (valid.empty() || cv::countNonZero(valid) == static_cast<int>(valid.total())) return;
  const int cols = (valid.cols + kDataCellPx - 1) / kDataCellPx, rows = (valid.rows + kDataCellPx - 1) / kDataCellPx;
  data_cells = cv::Mat::zeros(rows, cols, CV_8U);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x) {
      const cv::Rect cell = cv::Rect(x * kDataCellPx, y * kDataCellPx, kDataCellPx, kDataCellPx) &
                            cv::Rect(0, 0, valid.cols, valid.rows);
      data_cells.at<unsigned char>(y, x) = 2 * cv::countNonZero(valid(cell)) >= cell.area();
    }
}

void MapTile::update_bounds() {
  bounds.setEmpty();
  for (double x : {-0.5, rect.width - 0.5})
    for (double y : {-0.5, rect.height - 0.5}) bounds.extend(utm_of({x, y}));
}

std::pair<int, bool> map_utm_zone(const std::vector<NamedRaster>& rasters) {
  if (rasters.empty()) throw Error("map: no rasters");
  const GeoRaster& r = rasters[0].raster;
  const geo::LatLon c = r.pixel_to_latlon({(r.width() - 1) / 2.0, (r.height() - 1) / 2.0});
  return {geo::utm_zone(c), c.lat_deg >= 0};
}

std::size_t MapDatabase::feature_count() const {
  std::size_t n = 0;
  for (const auto& t : tiles) n += t.features.keypoints.size();
  return n;
}

bool is_map_database(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  char head[16] = {};
  f.read(head, 16);
  return f.gcount() == 16 && std::string(head, 15) == "SQLite format 3";
}

std::vector<NamedRaster> load_map_rasters(const std::filesystem::path& path, bool windowed) {
  if (!std::filesystem::exists(path)) throw Error(path.string() + ": no such map file");
  std::vector<NamedRaster> out;
  if (std::filesystem::is_directory(path)) {
    // A folder: every raster in it (not below it), by name; each source named by its path in
    // the folder, so that two folders' files of one name stay apart.
    const std::vector<std::filesystem::path> files = list_images(path, kMapRasterExtensions);
    if (files.empty())
      throw Error(path.string() + ": a folder with no raster in it (looked for .tif, .tiff, .vrt, .gpkg, .mbtiles, .jp2)");
    for (const auto& f : files) {
      auto r = load_map_rasters(f, windowed);
      for (auto& n : r) n.name = path.filename().string() + "/" + n.name;
      out.insert(out.end(), std::make_move_iterator(r.begin()), std::make_move_iterator(r.end()));
    }
    return out;
  }
  if (path.filename() == "map_metadata.txt" || path.extension() == ".txt") {
    std::ifstream in(path);
    std::string line;
    int lineno = 0;
    while (std::getline(in, line)) {
      ++lineno;
      std::istringstream ls(line);
      std::string name;
      double first = 0;
      if (!(ls >> name) || name[0] == '#' || !(ls >> first)) continue;  // blank, comment or header line
      try {
        out.push_back({name, GeoRaster::load_with_corners_file(path, name)});
      } catch (const Error& e) {
        throw Error(path.string() + ":" + std::to_string(lineno) + ": " + e.what());
      }
    }
    if (out.empty())
      throw Error(path.string() + ": lists no images (expected lines 'file top_left_lat top_left_lon "
                                  "bottom_right_lat bottom_right_lon')");
    return out;
  }
  out.push_back({path.filename().string(), windowed ? GeoRaster::open(path) : GeoRaster::load(path)});
  return out;
}

std::vector<NamedRaster> load_map_rasters(const std::vector<std::filesystem::path>& paths, bool windowed) {
  std::vector<NamedRaster> out;
  std::set<std::string> names;
  for (const auto& p : paths)
    for (auto& r : load_map_rasters(p, windowed)) {
      if (!names.insert(r.name).second)
        throw Error(p.string() + ": a map source named '" + r.name + "' is already in this map (rename the file)");
      out.push_back(std::move(r));
    }
  if (out.empty()) throw Error("map: no files given");
  // Files in other zones or CRSs join the map in its zone (the first file's): each tile's affine
  // is fitted to the exact transform into that zone, extended past its edge (db info prints
  // the worst residual).
  return out;
}

std::vector<std::pair<int, Tile>> map_tile_layout(const std::vector<NamedRaster>& rasters, const MapBuildOptions& o) {
  std::vector<std::pair<int, Tile>> out;
  for (std::size_t s = 0; s < rasters.size(); ++s)
    for (const Tile& t : make_tile_grid(rasters[s].raster.width(), rasters[s].raster.height(), o.tile_px, o.overlap))
      out.emplace_back(static_cast<int>(s), t);
  return out;
}

std::string feature_mismatch(const MapInfo& db, const std::string& type, const std::string& descriptor_params) {
  if (db.feature_type.empty()) return "";
  if (db.feature_type == type && db.descriptor_params == descriptor_params) return "";
  auto stage = [](const std::string& t, const std::string& p) { return p.empty() ? t : t + " (" + p + ")"; };
  const std::string what = db.feature_type != type ? "another feature type" : "other descriptor parameters";
  return "the map holds " + stage(db.feature_type, db.descriptor_params) + " features but the frames' are " +
         stage(type, descriptor_params) + ": " + what + ", so their descriptors cannot be compared. Rebuild the map " +
         "with the frames' stage (skyfix db build --features " + type + " --set key=value ...), or give the frames' " +
         "feature node the map's type and parameters";
}

ImageFeaturesFn map_extractor(const MapBuildOptions& o) {
  if (o.stage) return o.stage->make_extractor();
  auto ex = std::make_shared<const FeatureExtractor>(o.features);
  return [ex](const cv::Mat& image, const cv::Mat& mask) { return ex->extract(image, mask); };
}

MapTile make_map_tile(const NamedRaster& r, int source, const Tile& t, int zone, const ImageFeaturesFn& extract,
                      bool keep_image, double* affine_error_m) {
  MapTile m;
  m.source = source;
  m.rect = t.rect;
  // Least-squares affine to the exact transform on a 5x5 grid of the tile.
  Eigen::Matrix<double, 25, 3> A;
  Eigen::Matrix<double, 25, 2> B;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      const Eigen::Vector2d p(-0.5 + t.rect.width * j / 4.0, -0.5 + t.rect.height * i / 4.0);
      const geo::UtmCoord u = r.raster.pixel_to_utm(t.to_raster(p), zone);
      A.row(i * 5 + j) << p.x(), p.y(), 1;
      B.row(i * 5 + j) << u.easting_m, u.northing_m;
    }
  const Eigen::Matrix<double, 3, 2> X = A.colPivHouseholderQr().solve(B);
  m.px_to_utm = X.transpose();
  if (affine_error_m) *affine_error_m = ((A * X) - B).rowwise().norm().maxCoeff();
  m.gsd_m = std::sqrt(std::abs(m.px_to_utm.leftCols<2>().determinant()));
  m.update_bounds();
  cv::Mat mask;
  const cv::Mat pixels = r.raster.read_window(t.rect, &mask);  // from memory, or read now (GeoRaster::open)
  m.features = extract(pixels, mask);
  m.set_data_cells(mask);
  if (keep_image) m.image = pixels.clone();
  return m;
}

void parallel_tiles(int n, int threads, const std::function<void(int)>& fn) {
  const int t = std::max(1, std::min(n, threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency())));
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    for (int i; (i = next++) < n;) {
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = n;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < t; ++k) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

std::map<std::string, std::string> feature_settings(const MapBuildOptions& o) {
  const FeatureOptions& f = o.features;
  std::map<std::string, std::string> m;
  auto num = [](double v) {
    std::ostringstream s;
    s.precision(10);
    s << v;
    return s.str();
  };
  if (o.stage) {
    m["features"] = o.stage->type();
    m["feature_params"] = o.stage->params();
    m["descriptor_params"] = o.stage->descriptor_params();
  } else {
    m["features"] = f.kind;
    m["n_features"] = std::to_string(f.n_features);
    m["rootsift"] = f.rootsift ? "1" : "0";
    m["sift_contrast_threshold"] = num(f.sift_contrast_threshold);
    m["sift_edge_threshold"] = num(f.sift_edge_threshold);
    m["orb_fast_threshold"] = std::to_string(f.orb_fast_threshold);
    m["akaze_threshold"] = num(f.akaze_threshold);
    m["grid"] = std::to_string(f.grid_cols) + "x" + std::to_string(f.grid_rows);
    m["oversample"] = num(f.oversample);
    m["mask_black_borders"] = f.mask_black_borders ? std::to_string(f.black_level) : "off";
  }
  m["keep_images"] = o.keep_images ? "1" : "0";
  return m;
}

MapBuildPlan raster_build_plan(const std::vector<NamedRaster>& rasters, const MapBuildOptions& o) {
  if (rasters.empty()) throw Error("map: no rasters");
  MapBuildPlan plan;
  plan.settings = feature_settings(o);
  plan.settings["tile_px"] = std::to_string(o.tile_px);
  std::ostringstream ov;
  ov.precision(10);
  ov << o.overlap;
  plan.settings["overlap"] = ov.str();
  std::string src;
  for (const auto& r : rasters) {
    src += (src.empty() ? "" : ";") + r.name + ":" + std::to_string(r.raster.width()) + "x" +
           std::to_string(r.raster.height());
    plan.sources.push_back({r.name, r.raster.width(), r.raster.height()});
  }
  plan.settings["sources"] = src;
  std::tie(plan.utm_zone, plan.north) = map_utm_zone(rasters);
  const auto layout = std::make_shared<const std::vector<std::pair<int, Tile>>>(map_tile_layout(rasters, o));
  plan.tiles = static_cast<int>(layout->size());
  const int zone = plan.utm_zone;
  const bool keep = o.keep_images;
  plan.make = [&rasters, layout, zone, keep](int id, const ImageFeaturesFn& ex, double* err, ReferenceView*) {
    const auto& [s, t] = (*layout)[id];
    return make_map_tile(rasters[s], s, t, zone, ex, keep, err);
  };
  return plan;
}

MapDatabase build_map(const MapBuildPlan& plan, const MapBuildOptions& o,
                      const std::function<void(int, int)>& progress) {
  MapDatabase db;
  db.kind = plan.kind;
  db.build = o;
  db.map_sigma_m = o.map_sigma_m;
  db.utm_zone = plan.utm_zone;
  db.north = plan.north;
  db.sources = plan.sources;
  db.tiles.resize(plan.tiles);
  if (plan.kind == "views") db.views.resize(plan.tiles);
  std::vector<double> err(plan.tiles, 0);
  std::atomic<int> done{0};
  std::mutex progress_mutex;
  // One extractor per tile: detectors keep scratch state, and making one is cheap.
  parallel_tiles(plan.tiles, o.threads, [&](int i) {
    ReferenceView view;
    db.tiles[i] = plan.make(i, map_extractor(o), &err[i], &view);
    db.tiles[i].id = i;
    if (plan.kind == "views") db.views[i] = view;
    const int d = ++done;
    if (progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress(d, plan.tiles);
    }
  });
  db.max_affine_error_m = err.empty() ? 0 : *std::max_element(err.begin(), err.end());
  db.extractor = o.stage ? (db.tiles.empty() ? o.stage->type() : db.tiles.front().features.extractor)
                         : extractor_name(o.features);
  if (o.stage) {
    db.feature_type = o.stage->type();
    db.feature_params = o.stage->params();
    db.descriptor_params = o.stage->descriptor_params();
  }
  return db;
}

MapDatabase build_map(const std::vector<NamedRaster>& rasters, const MapBuildOptions& o,
                      const std::function<void(int, int)>& progress) {
  if (rasters.empty()) throw Error("build_map: no rasters");
  return build_map(raster_build_plan(rasters, o), o, progress);
}

}  // namespace skyfix
