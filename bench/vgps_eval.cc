// Map localization accuracy and speed on one (map, query source) pair, for several feature
// and filter choices, with the naive OpenCV approach on the same frames in the same run.
//
//   build/bin/vgps_eval --map ../shared/data/naip-nd/m_4709963_se_14_1_20180716.tif
//       --queries-from ../shared/data/naip-nd/m_4709963_se_14_1_20100629.tif
//       --features sift,orb,akaze --filters ransac,fgm --naive --count 50 --csv out.csv
//
// Queries follow ../shared/data/naip-nd/README.md's protocol (sensors/sim/query_frames.h).
// Without --queries-from the frames come from the map itself (same-year). Every cell prints
// one line and appends one CSV row: map, queries, features, filter, frames, localized, rate,
// false_fixes, rejected, lost, median_m, p90_m, ms_per_frame (localization only, features
// excluded), extract_ms (per frame).
//
// --truth-alignment: for each frame, where the frame's own pixels line up best on the map
// around its true place (gradient_alignment.h, +-64 px): how far apart the two rasters are
// there. Two years of an orthophoto disagree by metres, and at a seam by more; a fix "false"
// by the query raster's georeference may sit where the map's pixels put it.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "skyfix/estimators/evaluation/map_benchmark.h"
#include "skyfix/estimators/geometry/gradient_alignment.h"

#include <opencv2/imgproc.hpp>

namespace {

using namespace skyfix;

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"visual GPS accuracy on rendered queries, against the naive approach"};
  std::string map_path, query_path, features = "sift", filters = "ransac", csv_path;
  bool naive = false, verbose = false, truth_alignment = false;
  int count = 50, seed = 1, tile = 512, n_features = 2000, query_features = 1000;
  double overlap = 0.5, scale_min = 0.8, scale_max = 1.25, radius = 25, yaw_max = 360, tilt = 4;
  double sift_contrast = FeatureOptions{}.sift_contrast_threshold;
  TileMatcherOptions tm;
  app.add_option("--map", map_path, "map raster (GeoTIFF), or a comma list of rasters (one map of several years)")->required();
  app.add_option("--queries-from", query_path, "raster the queries are rendered from (default: the map)");
  app.add_option("--features", features, "comma list of sift, rootsift, orb, akaze");
  app.add_option("--filters", filters, "comma list of ransac, fgm, fgm+ransac");
  app.add_flag("--naive", naive, "also run the naive approach (one row per feature kind)");
  app.add_option("--count", count, "query frames");
  app.add_option("--seed", seed, "query set seed");
  app.add_option("--tile", tile, "map tile size, px");
  app.add_option("--overlap", overlap, "map tile overlap");
  app.add_option("--map-features", n_features, "features per map tile");
  app.add_option("--query-features", query_features, "features per query frame");
  app.add_option("--sift-contrast", sift_contrast, "SIFT contrast threshold, map and queries (default OpenCV's 0.04)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--scale-min", scale_min, "query scale range (map px per frame px)");
  app.add_option("--scale-max", scale_max);
  app.add_option("--yaw-max", yaw_max, "query headings drawn from [0, this)");
  app.add_option("--tilt", tilt, "query tilt (corner jitter), degrees");
  app.add_option("--radius", radius, "localized when within this many metres");
  app.add_option("--ratio", tm.ratio, "tile_matcher ratio test");
  app.add_option("--min-inliers", tm.min_inliers, "tile_matcher min_inliers gate");
  app.add_option("--threshold", tm.threshold_px, "tile_matcher inlier threshold, px");
  app.add_option("--candidates", tm.candidates, "tile_matcher candidates");
  app.add_option("--fit-method", tm.fit_method, "tile_matcher fit_method");
  app.add_option("--fit-model", tm.fit_model, "tile_matcher fit_model");
  app.add_flag("--verbose", verbose, "one line per frame: status, error, horizontal sigma (radial), reason");
  app.add_option("--guided-rounds", tm.guided_rounds, "tile_matcher guided_rounds");
  app.add_option("--guided-radius", tm.guided_radius_px, "tile_matcher guided_radius_px");
  app.add_option("--guided-ratio", tm.guided_ratio, "tile_matcher guided_ratio");
  app.add_option("--refine-method", tm.refine_method, "tile_matcher refine_method");
  app.add_option("--refine-homography", tm.refine_homography,
                 "tile_matcher refine_homography: a homography through the final matches (true, false)");
  app.add_option("--dense-check", tm.dense_check, "tile_matcher dense_check: the gradient alignment test (true, false)");
  app.add_option("--csv", csv_path, "append one row per cell to this CSV");
  app.add_flag("--truth-alignment", truth_alignment,
               "per frame: how far from its true place the frame's pixels line up best on the map (metres)");
  CLI11_PARSE(app, argc, argv);

  try {
    // --map takes one raster or a comma list (a map made of several years).
    std::vector<NamedRaster> rasters;
    std::vector<std::filesystem::path> map_files;
    for (const auto& p : split(map_path)) map_files.emplace_back(p);
    rasters = load_map_rasters(map_files);
    const GeoRaster& map = rasters.front().raster;
    const GeoRaster src = query_path.empty() ? map : GeoRaster::load(query_path);
    sim::QueryOptions qo;
    qo.count = count;
    qo.seed = seed;
    qo.scale_min = scale_min, qo.scale_max = scale_max;
    qo.yaw_max_deg = yaw_max;
    qo.tilt_deg = tilt;
    std::string map_name;
    for (const auto& r : rasters) map_name += (map_name.empty() ? "" : "+") + r.name;
    const std::string q_name = std::filesystem::path(query_path.empty() ? map_path : query_path).filename().string();
    const BenchDataset d = make_bench_dataset(map_name, rasters, src, qo);
    if (truth_alignment) {
      cv::Mat map_gray = map.image();
      if (map_gray.channels() == 3) cv::cvtColor(map_gray, map_gray, cv::COLOR_BGR2GRAY);
      GradientAlignmentOptions ga;
      ga.search_px = 64;
      for (std::size_t i = 0; i < d.queries.size(); ++i) {
        const sim::QueryFrame& q = d.queries[i];
        // Frame px -> source px -> UTM -> map px, through the frame's corners.
        std::vector<cv::Point2f> from, to;
        for (const cv::Point2f c : {cv::Point2f(0, 0), cv::Point2f(q.image.cols - 1.f, 0),
                                    cv::Point2f(q.image.cols - 1.f, q.image.rows - 1.f), cv::Point2f(0, q.image.rows - 1.f)}) {
          const cv::Vec3d s = q.frame_to_map * cv::Vec3d(c.x, c.y, 1);
          const Eigen::Vector2d m = map.utm_to_pixel(src.pixel_to_utm({s[0] / s[2], s[1] / s[2]}, map.utm_zone()));
          from.push_back(c);
          to.emplace_back(static_cast<float>(m.x()), static_cast<float>(m.y()));
        }
        cv::Mat gray = q.image;
        if (gray.channels() == 3) cv::cvtColor(gray, gray, cv::COLOR_BGR2GRAY);
        const GradientAlignment a = gradient_alignment(gray, gray > 8, map_gray, map.mask(),
                                                       cv::Matx33d(cv::getPerspectiveTransform(from, to)), ga);
        std::printf("  %3zu truth alignment: peak %.1f m from the true place (%+.0f, %+.0f frame px), margin %.2f, z %.2f\n",
                    i, std::hypot(a.shift_px.x, a.shift_px.y) * q.scale * src.gsd_m(), a.shift_px.x, a.shift_px.y,
                    a.margin_z, a.z);
      }
    }
    const bool new_csv = !csv_path.empty() && !std::filesystem::exists(csv_path);
    std::ofstream csv;
    if (!csv_path.empty()) {
      csv.open(csv_path, std::ios::app);
      if (new_csv)
        csv << "map,queries,features,filter,frames,localized,rate,false_fixes,rejected,lost,median_m,p90_m,"
               "ms_per_frame,extract_ms\n";
    }
    auto row = [&](const CellResult& c) {
      const LocalizationScore& s = c.score;
      std::printf("%-6s %-11s %s, %.1f ms/frame (+%.1f ms features)\n", c.features.c_str(),
                  (c.matcher == "naive" ? "naive" : c.filter).c_str(), to_string(s).c_str(), c.ms_per_frame,
                  c.extract_ms);
      if (verbose)
        for (std::size_t i = 0; i < c.fixes.size(); ++i)
          std::printf("  %3zu %-8s %4d inl err %8.1f m  sigma %6.1f m  %s\n", i, msg::to_string(c.fixes[i].status),
                      c.fixes[i].inliers,
                      std::hypot(c.fixes[i].east_m - d.truth_en[i].first, c.fixes[i].north_m - d.truth_en[i].second),
                      std::sqrt(c.fixes[i].covariance_enu(0, 0) + c.fixes[i].covariance_enu(1, 1)),
                      c.fixes[i].reason.c_str());
      std::fflush(stdout);
      if (csv.is_open())
        csv << map_name << ',' << q_name << ',' << c.features << ',' << (c.matcher == "naive" ? "naive" : c.filter)
            << ',' << s.frames << ',' << s.localized << ',' << s.rate() << ',' << s.false_fixes << ',' << s.rejected
            << ',' << s.lost << ',' << s.median_error_m << ',' << s.p90_error_m << ',' << c.ms_per_frame << ','
            << c.extract_ms << '\n';
    };
    BenchMapOptions mo;
    mo.tile_px = tile;
    mo.overlap = overlap;
    mo.map_features = n_features;
    mo.query_features = query_features;
    for (const std::string& f : split(features)) {
      BenchFeatures bf = builtin_features(f);
      bf.builtin->sift_contrast_threshold = sift_contrast;
      const FeatureSet fs = prepare_features(d, bf, mo, naive);
      for (const std::string& filter : split(filters)) row(run_cell(d, fs, tm.matcher, filter, tm, radius));
      if (naive) row(run_cell(d, fs, "naive", "ransac", tm, radius));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vgps_eval: %s\n", e.what());
    return 1;
  }
  return 0;
}
