// A map database at scale: how long it takes to open, how much memory a global search holds,
// how often the global codes rank the frame's true tile in the top k (retrieval recall), and
// how many frames the kidnapped search localizes, in what time per frame (features excluded).
// Not a Google Benchmark: a CLI run whose figures go to docs/results.md (scripts/map_scale.sh
// runs the whole study).
//
//   skyfix simulate configs/sim/default.toml --set world.size_px=8192 --set output.path=w
//   skyfix db build --map w/world.tif --out w/map.db
//   skyfix queries --map w/world.tif --out w/q --count 30
//   build/bin/map_scale --map w/map.db --queries w/q --gsd-known
//
// Frames come from a `skyfix queries` folder (NNNN.png and truth.csv). --gsd-known gives each
// frame its true ground resolution (truth.csv's scale times the map's), as a camera with a
// known focal length and height would have. A frame is localized when its fix is ok within
// --radius of the truth, a false fix when it is ok beyond it. The true tiles of a frame are
// those whose central half (a quarter of the tile from each edge) holds the frame's centre.
#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "skyfix/core/geo/geodesy.h"
#include "skyfix/estimators/features/extractor.h"
#include "skyfix/estimators/localization/map_store.h"
#include "skyfix/estimators/localization/tile_matcher.h"

namespace {

using namespace skyfix;
using Clock = std::chrono::steady_clock;

double since_ms(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// A line of /proc/self/status in MB (VmRSS: now; VmHWM: the peak).
double proc_mb(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind(key, 0) == 0) return std::stod(line.substr(std::strlen(key) + 1)) / 1024.0;
  return NAN;
}

struct Truth {
  std::filesystem::path image;
  double east_m = 0, north_m = 0, scale = 1;
};

std::vector<Truth> read_truth(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw Error(file.string() + ": cannot read (a `skyfix queries` folder has one)");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  {
    std::stringstream s(line);
    for (std::string c; std::getline(s, c, ',');) head.push_back(c);
  }
  auto col = [&](const std::string& name) {
    const auto it = std::find(head.begin(), head.end(), name);
    if (it == head.end()) throw Error(file.string() + ": no column '" + name + "'");
    return static_cast<std::size_t>(it - head.begin());
  };
  const std::size_t ci = col("image"), ce = col("easting_m"), cn = col("northing_m"), cs = col("scale");
  std::vector<Truth> out;
  while (std::getline(in, line)) {
    std::vector<std::string> v;
    std::stringstream s(line);
    for (std::string c; std::getline(s, c, ',');) v.push_back(c);
    if (v.size() < head.size()) continue;
    out.push_back({file.parent_path() / v[ci], std::stod(v[ce]), std::stod(v[cn]), std::stod(v[cs])});
  }
  return out;
}

std::vector<int> parse_ks(const std::string& s) {
  std::vector<int> ks;
  std::stringstream in(s);
  for (std::string c; std::getline(in, c, ',');) ks.push_back(std::stoi(c));
  return ks;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"a map database at scale: open time, memory, retrieval recall, kidnapped localization"};
  std::string map_path, ks_text = "1,3,6,10,20,50";
  std::vector<std::string> queries, outside;
  double cache_mb = 256, radius = 10;
  bool gsd_known = false, verbose = false;
  int query_features = 1500, frames = 0;
  TileMatcherOptions tm;
  tm.mode = "global";
  app.add_option("--map", map_path, "tile database (skyfix db build)")->required();
  app.add_option("--queries", queries, "`skyfix queries` folders (NNNN.png, truth.csv) cut from the map")->required();
  app.add_option("--outside", outside, "`skyfix queries` folders cut from elsewhere: every fix of theirs is false");
  app.add_option("--k", ks_text, "retrieval recall at these k (comma list)");
  app.add_option("--cache-mb", cache_mb, "tile cache budget, MB");
  app.add_option("--radius", radius, "a fix within this many metres is right; beyond it, false");
  app.add_option("--query-features", query_features, "SIFT features per frame (configs/vgps.toml: 1500)");
  app.add_option("--frames", frames, "the first N frames only (0: all)");
  app.add_flag("--gsd-known", gsd_known, "frames carry their true ground resolution (known focal length and height)");
  app.add_option("--candidates", tm.candidates, "tile_matcher candidates")->capture_default_str();
  app.add_option("--retrieval", tm.retrieval, "tile_matcher retrieval: auto, codes, vote")->capture_default_str();
  app.add_option("--expected-false-fixes", tm.expected_false_fixes, "tile_matcher gate")->capture_default_str();
  app.add_flag("--verbose", verbose, "one line per frame");
  CLI11_PARSE(app, argc, argv);
  try {
    const double rss0 = proc_mb("VmRSS:");
    auto t0 = Clock::now();
    MapStoreOptions so;
    so.cache_mb = cache_mb;
    const auto store = MapStore::open(map_path, so);
    const double open_ms = since_ms(t0);
    t0 = Clock::now();
    TileMatcher matcher(store, tm);
    const double matcher_ms = since_ms(t0);
    t0 = Clock::now();
    const GlobalIndex* index = store->global_index();
    const double index_ms = since_ms(t0);
    std::printf("map %s: %d tiles, %.1f MB on disk, format %d\n", map_path.c_str(), store->size(),
                std::filesystem::file_size(map_path) / 1e6, store->format());
    std::printf("open %.1f ms, matcher %.1f ms (ranking by %s), global index read in %.1f ms: %.1f KB of tile "
                "words (%.0f B/tile, %.1f words/tile), vocabulary of %d words %.1f MB\n",
                open_ms, matcher_ms, matcher.ranking().c_str(), index_ms, index ? index->index.bytes() / 1e3 : 0.0,
                index ? double(index->index.bytes()) / store->size() : 0.0,
                index ? double(index->index.entries()) / store->size() : 0.0, index ? index->vocabulary.words() : 0,
                index ? index->vocabulary.bytes() / 1e6 : 0.0);
    std::printf("resident after open %.1f MB (%.1f MB before)\n", proc_mb("VmRSS:"), rss0);

    std::vector<Truth> truth;
    for (const auto& q : queries) {
      auto t = read_truth(std::filesystem::path(q) / "truth.csv");
      truth.insert(truth.end(), t.begin(), t.end());
    }
    if (frames > 0 && static_cast<int>(truth.size()) > frames) truth.resize(frames);
    std::vector<Truth> elsewhere;
    for (const auto& q : outside) {
      auto t = read_truth(std::filesystem::path(q) / "truth.csv");
      elsewhere.insert(elsewhere.end(), t.begin(), t.end());
    }
    const std::vector<int> ks = parse_ks(ks_text);
    const int kmax = *std::max_element(ks.begin(), ks.end());
    FeatureOptions fo;
    fo.n_features = query_features;
    const FeatureExtractor extractor(fo);
    const double map_gsd = map_store_ground_resolution_m(map_path);
    auto frame_features = [&](const Truth& tr) {
      const cv::Mat img = cv::imread(tr.image.string(), cv::IMREAD_COLOR);
      if (img.empty()) throw Error(tr.image.string() + ": cannot read");
      msg::Features f = extractor.extract(img);
      f.image.pixels = img;
      f.image.source = tr.image.filename().string();
      if (gsd_known) f.image.gsd_m = tr.scale * map_gsd;
      return f;
    };
    std::vector<int> hits(ks.size(), 0);
    int localized = 0, false_fixes = 0, rejected = 0, lost = 0, with_truth_tile = 0;
    std::vector<double> ms, rank_ms, errors;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const Truth& tr = truth[i];
      msg::Features f = frame_features(tr);
      // The true tiles: their central half holds the frame centre.
      const Eigen::Vector2d at(tr.east_m, tr.north_m);
      std::vector<int> truth_tiles;
      for (int id : store->tiles_near(at, 0)) {
        const Eigen::AlignedBox2d b = store->tile_header(id).bounds;
        const Eigen::Vector2d d = (at - b.center()).cwiseAbs(), q = b.sizes() / 4;
        if (d.x() <= q.x() && d.y() <= q.y()) truth_tiles.push_back(id);
      }
      with_truth_tile += !truth_tiles.empty();
      t0 = Clock::now();
      const auto ranked = matcher.rank_tiles(f, kmax);
      rank_ms.push_back(since_ms(t0));
      int first = -1;
      for (std::size_t r = 0; r < ranked.size() && first < 0; ++r)
        if (std::find(truth_tiles.begin(), truth_tiles.end(), ranked[r].first) != truth_tiles.end())
          first = static_cast<int>(r);
      for (std::size_t j = 0; j < ks.size(); ++j) hits[j] += first >= 0 && first < ks[j];
      t0 = Clock::now();
      const LocalizeResult r = matcher.localize_global(f);
      ms.push_back(since_ms(t0));
      const double err = std::hypot(r.pose.east_m - tr.east_m, r.pose.north_m - tr.north_m);
      const bool ok = r.pose.status == msg::FixStatus::kOk;
      if (ok && err <= radius) ++localized, errors.push_back(err);
      else if (ok) ++false_fixes;
      else if (r.pose.status == msg::FixStatus::kRejected) ++rejected;
      else ++lost;
      if (verbose)
        std::printf("  %s %-8s rank of true tile %3d  err %8.1f m  %3d inliers  log10 NFA %6.2f  %.1f ms  %s\n",
                    tr.image.filename().c_str(), msg::to_string(r.pose.status), first, ok ? err : NAN, r.pose.inliers, r.log10_nfa,
                    ms.back(), r.pose.reason.c_str());
    }
    int outside_false = 0;
    for (const Truth& tr : elsewhere) {
      const LocalizeResult r = matcher.localize_global(frame_features(tr));
      outside_false += r.pose.status == msg::FixStatus::kOk;
      if (verbose && r.pose.status == msg::FixStatus::kOk)
        std::printf("  outside %s: a false fix, %d inliers, log10 NFA %.2f\n", tr.image.filename().c_str(),
                    r.pose.inliers, r.log10_nfa);
    }
    const int n = static_cast<int>(truth.size());
    auto pct = [](std::vector<double> v, double p) {
      if (v.empty()) return double(NAN);
      std::sort(v.begin(), v.end());
      return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))];
    };
    std::printf("frames %d (%d over a tile's central half)\n", n, with_truth_tile);
    std::printf("retrieval recall:");
    for (std::size_t j = 0; j < ks.size(); ++j) std::printf(" @%d %.1f%%", ks[j], 100.0 * hits[j] / std::max(1, n));
    std::printf("\n");
    std::printf("localized %d/%d (%.1f%%) within %.0f m, false %d, rejected %d, lost %d; median error %.2f m\n",
                localized, n, 100.0 * localized / std::max(1, n), radius, false_fixes, rejected, lost, pct(errors, 0.5));
    if (!elsewhere.empty())
      std::printf("frames from outside the map: %zu, false fixes %d\n", elsewhere.size(), outside_false);
    std::printf("global search per frame: median %.1f ms, p90 %.1f ms (ranking: median %.2f ms)\n", pct(ms, 0.5),
                pct(ms, 0.9), pct(rank_ms, 0.5));
    const auto cs = store->cache_stats();
    std::printf("cache: %lld reads, %lld hits, %lld evictions, %.1f of %.1f MB; peak resident %.1f MB\n", cs.reads,
                cs.hits, cs.evictions, cs.bytes / 1e6, cs.budget / 1e6, proc_mb("VmHWM:"));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "map_scale: %s\n", e.what());
    return 1;
  }
  return 0;
}
