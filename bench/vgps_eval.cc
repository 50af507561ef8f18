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
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "skyfix/estimators/features/extractor.h"
#include "skyfix/estimators/localization/evaluation.h"
#include "skyfix/estimators/localization/naive_baseline.h"
#include "skyfix/estimators/localization/tile_matcher.h"
#include "skyfix/sensors/sim/query_frames.h"

namespace {

using namespace skyfix;
using Clock = std::chrono::steady_clock;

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

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"visual GPS accuracy on rendered queries, against the naive approach"};
  std::string map_path, query_path, features = "sift", filters = "ransac", csv_path;
  bool naive = false, verbose = false;
  int count = 50, seed = 1, tile = 512, n_features = 2000, query_features = 1000;
  double overlap = 0.5, scale_min = 0.8, scale_max = 1.25, radius = 25, yaw_max = 360, tilt = 4;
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
  app.add_flag("--verbose", verbose, "one line per frame: status, error, reason");
  app.add_option("--guided-rounds", tm.guided_rounds, "tile_matcher guided_rounds");
  app.add_option("--guided-radius", tm.guided_radius_px, "tile_matcher guided_radius_px");
  app.add_option("--guided-ratio", tm.guided_ratio, "tile_matcher guided_ratio");
  app.add_option("--refine-method", tm.refine_method, "tile_matcher refine_method");
  app.add_option("--csv", csv_path, "append one row per cell to this CSV");
  CLI11_PARSE(app, argc, argv);

  try {
    // --map takes one raster or a comma list (a map made of several years).
    std::vector<NamedRaster> rasters;
    for (const auto& p : split(map_path)) rasters.push_back({std::filesystem::path(p).filename().string(), GeoRaster::load(p)});
    const GeoRaster& map = rasters.front().raster;
    const GeoRaster src = query_path.empty() ? map : GeoRaster::load(query_path);
    sim::QueryOptions qo;
    qo.count = count;
    qo.seed = seed;
    qo.scale_min = scale_min, qo.scale_max = scale_max;
    qo.yaw_max_deg = yaw_max;
    qo.tilt_deg = tilt;
    const auto queries = sim::make_queries(src, qo);
    std::vector<std::pair<double, double>> truth;
    for (const auto& q : queries) {
      // Truth in the map's frame: the same ground point, through lat/lon.
      const auto u = geo::to_utm(q.truth, map.utm_zone());
      truth.emplace_back(u.easting_m, u.northing_m);
    }
    const bool new_csv = !csv_path.empty() && !std::filesystem::exists(csv_path);
    std::ofstream csv;
    if (!csv_path.empty()) {
      csv.open(csv_path, std::ios::app);
      if (new_csv)
        csv << "map,queries,features,filter,frames,localized,rate,false_fixes,rejected,lost,median_m,p90_m,"
               "ms_per_frame,extract_ms\n";
    }
    std::string map_name;
    for (const auto& r : rasters) map_name += (map_name.empty() ? "" : "+") + r.name;
    const std::string q_name = std::filesystem::path(query_path.empty() ? map_path : query_path).filename().string();
    auto row = [&](const std::string& f, const std::string& filter, const LocalizationScore& s, double ms, double ex_ms) {
      std::printf("%-6s %-11s %s, %.1f ms/frame (+%.1f ms features)\n", f.c_str(), filter.c_str(), to_string(s).c_str(),
                  ms, ex_ms);
      std::fflush(stdout);
      if (csv.is_open())
        csv << map_name << ',' << q_name << ',' << f << ',' << filter << ',' << s.frames << ',' << s.localized << ','
            << s.rate() << ',' << s.false_fixes << ',' << s.rejected << ',' << s.lost << ',' << s.median_error_m << ','
            << s.p90_error_m << ',' << ms << ',' << ex_ms << '\n';
    };

    for (const std::string& f : split(features)) {
      FeatureOptions fo;
      fo.kind = f == "rootsift" ? "sift" : f;
      fo.rootsift = f == "rootsift";
      fo.n_features = n_features;
      MapBuildOptions bo;
      bo.tile_px = tile;
      bo.overlap = overlap;
      bo.features = fo;
      bo.keep_images = false;
      auto db = std::make_shared<const MapDatabase>(build_map(rasters, bo));
      FeatureOptions qf = fo;
      qf.n_features = query_features;
      const FeatureExtractor ex(qf);
      std::vector<msg::Features> qfeat;
      const auto t0 = Clock::now();
      for (const auto& q : queries) qfeat.push_back(ex.extract(q.image));
      const double ex_ms = ms_since(t0) / queries.size();
      for (const std::string& filter : split(filters)) {
        TileMatcherOptions o = tm;
        o.filter = filter;
        TileMatcher m(db, o);
        std::vector<msg::PoseEstimate> fixes;
        const auto t1 = Clock::now();
        for (std::size_t i = 0; i < qfeat.size(); ++i) {
          fixes.push_back(m.localize_global(qfeat[i]).pose);
          if (verbose)
            std::printf("  %3zu %-8s %4d inl err %8.1f m  %s\n", i, msg::to_string(fixes.back().status), fixes.back().inliers,
                        std::hypot(fixes.back().east_m - truth[i].first, fixes.back().north_m - truth[i].second),
                        fixes.back().reason.c_str());
        }
        row(f, filter, score_fixes(fixes, truth, radius), ms_since(t1) / queries.size(), ex_ms);
      }
      if (naive) {
        std::vector<msg::PoseEstimate> fixes;
        const auto t1 = Clock::now();
        // The protocol's naive tiling: 256 px at 50% overlap.
        MapBuildOptions nb = bo;
        nb.tile_px = 256, nb.overlap = 0.5;
        const MapDatabase naive_db = build_map(rasters, nb);
        for (const auto& qf2 : qfeat) fixes.push_back(naive_localize(qf2, naive_db).pose);
        row(f, "naive", score_fixes(fixes, truth, radius), ms_since(t1) / queries.size(), ex_ms);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vgps_eval: %s\n", e.what());
    return 1;
  }
  return 0;
}
