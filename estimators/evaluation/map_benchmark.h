// Map-localization benchmarks: one cell of a features x matcher x filter x data set matrix,
// and the rotation study (matching rate against rotation angle). `skyfix bench` and
// bench/vgps_eval run these; they hold no I/O beyond the writers at the end.
//
//   BenchDataset d = make_bench_dataset("naip 2016->2018", {{"2016", map}}, queries_raster, qo);
//   FeatureSet f = prepare_features(d, builtin_features("sift"), BenchMapOptions{}, /*naive=*/true);
//   // or any node type that emits Features: stage_features(FeatureStage(registry, StageSpec::parse("kaze")))
//   CellResult c = run_cell(d, f, "bf", "ransac", TileMatcherOptions{}, 25);
//   c.score.rate(); c.ms_per_frame; c.inlier_ratio;
//
// Definitions:
//   localized, false fix, median/p90 error: estimators/localization/evaluation.h (a fix within
//     radius_m of the truth; the naip-nd README's protocol)
//   ms_per_frame  localization only: not the query's features (extracted once, `extract_ms`),
//                 the map's (`map_build_s`) or the matcher's setup (`setup_s`)
//   inlier_ratio  mean over frames that reached a model of inliers / tentative matches on
//                 the tile the pose came from
//
// Rotation study (the swarm paper's table): each query frame is rendered at heading
// `angle` (same places, scales and photometry at every angle), its "database frame" is the
// north-up crop of the map at the same centre and scale. Features are matched between the
// two with brute force, Lowe's ratio test and a mutual check; a match is correct when the
// true frame -> database-frame transform puts it within `threshold_px` of its partner.
//   matching rate    correct matches / tentative matches, over all frames of the angle
//   frames matched   frames whose RANSAC homography (from the tentative matches) puts the
//                    frame centre within threshold_px of the truth
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "skyfix/estimators/features/extractor.h"
#include "skyfix/estimators/localization/evaluation.h"
#include "skyfix/estimators/localization/map_database.h"
#include "skyfix/estimators/localization/tile_matcher.h"
#include "skyfix/sensors/sim/query_frames.h"

namespace skyfix {

struct BenchDataset {
  std::string name;
  std::vector<NamedRaster> map;                    // one map (several rasters: several years)
  std::vector<sim::QueryFrame> queries;            // rendered from the query raster
  std::vector<std::pair<double, double>> truth_en;  // UTM (E, N) of each frame centre, map's zone
};

// Renders the queries from `source` (sim::make_queries) and their truth in the map's zone.
BenchDataset make_bench_dataset(std::string name, std::vector<NamedRaster> map, const GeoRaster& source,
                                const sim::QueryOptions& q);

struct BenchMapOptions {
  int tile_px = 512;
  double overlap = 0.5;
  int map_features = 2000;    // per map tile
  int query_features = 1000;  // per query frame
  static void declare(Schema<BenchMapOptions>& s);
};

// The feature stage of a bench row: a built-in kind (FeatureOptions) or a FeatureStage (any
// node type that emits Features, plugins included), with the feature count set per use.
struct BenchFeatures {
  std::string label;                          // in the tables: "sift", "rootsift", "sift n_features=1000", "kaze"
  std::optional<FeatureOptions> builtin;      // one of these two
  std::shared_ptr<const FeatureStage> stage;
  // An extractor keeping about `n` features (a stage without n_features ignores it); one per thread.
  ImageFeaturesFn extractor(int n) const;
  // Sets the map build's features to this stage with `n` per tile.
  void apply(MapBuildOptions& o, int n) const;
};
// sift, rootsift, orb, akaze on FeatureOptions (no plugins needed). Throws Error otherwise.
BenchFeatures builtin_features(const std::string& kind);
// `label` empty: the stage text as written.
BenchFeatures stage_features(const FeatureStage& stage, std::string label = "");

// One feature kind over one data set: the map database, the naive approach's database (256 px
// tiles at 50% overlap, the protocol's) when asked, and the queries' features.
struct FeatureSet {
  std::string kind;  // the BenchFeatures label
  std::shared_ptr<const MapDatabase> db, naive_db;
  std::vector<msg::Features> queries;
  double extract_ms = 0;  // per query frame
  double map_build_s = 0;
};

FeatureSet prepare_features(const BenchDataset& d, const BenchFeatures& features, const BenchMapOptions& o, bool naive);

struct CellResult {
  std::string dataset, features, matcher, filter;
  LocalizationScore score;
  double ms_per_frame = 0, extract_ms = 0, map_build_s = 0;
  double setup_s = 0;  // the matcher's own setup (tile_matcher's retrieval index), not in ms_per_frame
  double inlier_ratio = NAN;
  int modelled = 0;  // frames that reached a model (the inlier ratio's denominator)
  std::vector<msg::PoseEstimate> fixes;  // per query frame
};

// A cell's matcher and filter when they are stages (node types, estimators/matching/
// matching_stages.h) rather than tile_matcher's built-in names; null: the name is a built-in.
struct CellStages {
  std::shared_ptr<const MatcherStage> matcher;
  std::shared_ptr<const FilterStage> filter;
};

// matcher: "bf" or "flann" (tile_matcher's descriptor matcher, global search, no prior),
// "naive" (the naive approach; `filter` is then its own RANSAC and must be "ransac"), or the
// label of `stages.matcher`; filter: ransac, fgm, fgm+ransac, or the label of `stages.filter`.
CellResult run_cell(const BenchDataset& d, const FeatureSet& f, const std::string& matcher, const std::string& filter,
                    const TileMatcherOptions& base, double radius_m, const CellStages& stages = {});

struct RotationOptions {
  std::vector<double> angles_deg{0, 45, 90, 135, 180, 225, 270, 315};
  int count = 30;             // places
  int n_features = 1000;      // per frame, both frames
  double ratio = 0.8;         // Lowe's ratio test
  double threshold_px = 3;    // correct-match and centre tolerance
  template <class O>
  static void declare_fields(Schema<O>& s);
  static void declare(Schema<RotationOptions>& s) { declare_fields(s); }
};

struct RotationResult {
  std::string dataset, features;
  double angle_deg = 0;
  int frames = 0, tentative = 0, correct = 0, frames_matched = 0;
  double matching_rate() const { return tentative ? double(correct) / tentative : 0; }
};

// `q` gives the places, scales and photometry (its yaw range and count are replaced).
std::vector<RotationResult> rotation_study(const std::string& dataset, const GeoRaster& map, const GeoRaster& source,
                                           const sim::QueryOptions& q, const BenchFeatures& features,
                                           const RotationOptions& o);

// Writers. CSV columns are fixed (documented in docs/user-guide.md, "Comparing matchers").
void write_cells_csv(const std::vector<CellResult>& cells, const std::filesystem::path& file);
void write_rotation_csv(const std::vector<RotationResult>& rows, const std::filesystem::path& file);
// One table per data set; `metrics` picks the columns: rate, error, false_fixes, time,
// inlier_ratio (all when empty).
std::string cells_markdown(const std::vector<CellResult>& cells, const std::vector<std::string>& metrics);
// One table per data set: rows angle, columns feature kinds, "matching rate (frames matched)".
std::string rotation_markdown(const std::vector<RotationResult>& rows);
std::string cell_label(const CellResult& c);  // "sift + bf + ransac", "sift + naive"
// {"cells": [{dataset, features, matcher, filter, frames, localized, rate, ...}], "rotation": [...]}
std::string bench_json(const std::vector<CellResult>& cells, const std::vector<RotationResult>& rotation);

template <class O>
void RotationOptions::declare_fields(Schema<O>& s) {
  using T = RotationOptions;
  s.template param<std::vector<double>>("angles_deg", &T::angles_deg)
      .range(-360, 360)
      .unit("deg")
      .doc("rotation angles of the query frames");
  s.template param<int>("count", &T::count).range(1, 10000).doc("places (frame pairs) per angle");
  s.template param<int>("n_features", &T::n_features).range(10, 100000).doc("features per frame");
  s.template param<double>("ratio", &T::ratio).range(0.1, 1).doc("Lowe's ratio test of the matching");
  s.template param<double>("threshold_px", &T::threshold_px)
      .range(0.1, 50)
      .unit("px")
      .doc("a match is correct within this of the truth; a frame is matched when its centre is");
}

}  // namespace skyfix
