// The bench config (`skyfix bench CONFIG`): its sections, read and checked in one pass with
// every stage it names made from the node types (plugins included) before any data set loads.
// `skyfix describe bench` prints bench_schema() (apps/cli_bench.h).
#pragma once

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <toml++/toml.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <ctime>
#include <fstream>
#include <iostream>
#include <mutex>
#include <set>
#include <thread>

#include "skyfix/apps/cli.h"
#include "skyfix/core/base/log.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/core/config/config.h"
#include "skyfix/core/config/sections.h"
#include "skyfix/core/graph/executor.h"
#include "skyfix/core/graph/graph.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/core/graph/inline_node.h"
#include "skyfix/estimators/matching/matching_stages.h"
#include "skyfix/estimators/evaluation/map_benchmark.h"
#include "skyfix/sensors/sim/simulator.h"

namespace skyfix::cli::bench {

namespace fs = std::filesystem;

inline const char* const kStageDoc =
    "feature stages, each a node type that takes an Image and emits Features: a name (sift, orb, akaze, a plugin's "
    "type; rootsift is sift rootsift=true), stage text (\"sift n_features=1000\") or an inline table ({ type = "
    "\"sift\", rootsift = true }); n_features is set per use ([map] map_features, query_features)";
inline const std::vector<std::string> kMetrics{"rate", "false_fixes", "error", "inlier_ratio", "time"};

struct BenchSection {
  fs::path output = "out/bench";
  int jobs = 1;
  double radius_m = 25;
  std::vector<std::string> metrics = kMetrics;
  bool plots = true;
  static void declare(Schema<BenchSection>& s) {
    using T = BenchSection;
    s.param("output", &T::output).doc("folder for results.csv, results.md, results.json, rotation.csv and plots/ "
                                      "(relative to the config file; created)");
    s.param("jobs", &T::jobs).range(1, 256).doc("cells run in parallel (--jobs overrides); with more than one, "
                                                "OpenCV runs single-threaded in each");
    s.param("radius_m", &T::radius_m).range(0.1, 100000).unit("m").doc("a fix within this of the truth is localized");
    s.param("metrics", &T::metrics).choices(kMetrics).doc("columns of the Markdown table (results.csv has them all)");
    s.param("plots", &T::plots).doc("write PNG plots with scripts/plot_bench.py (Debian's python3-matplotlib)");
  }
};

struct MatrixSection {
  std::vector<std::string> features{"sift", "orb", "akaze"};
  std::vector<std::string> matchers{"bf", "naive"};
  std::vector<std::string> filters{"ransac", "fgm"};
  std::vector<std::string> datasets;
  static void declare(Schema<MatrixSection>& s) {
    using T = MatrixSection;
    s.param("features", &T::features).doc(std::string(kStageDoc) + "; each gets its own map database");
    s.param("matchers", &T::matchers)
        .doc("bf, flann: tile_matcher's descriptor matcher (global search, no prior); naive: match every 256 px tile "
             "by brute force, 0.75 ratio, RANSAC homography, most inliers wins (the naip-nd protocol's baseline; "
             "it takes no filter); or a matcher stage in tile_matcher's place: a node type with two Features "
             "inputs (frame, tile) and a Matches output, as a name, stage text or inline table "
             "(\"matcher ratio=0.8\", a plugin's)");
    s.param("filters", &T::filters)
        .doc("tile_matcher's outlier rejection: ransac, fgm, fgm+ransac, or a filter stage in its place: a node type "
             "with a Matches input and Matches and Homography outputs (\"ransac method=usac_magsac\", a plugin's)");
    s.param("datasets", &T::datasets).doc("names of the data set sections to run (each a [name] table)");
  }
};

struct DatasetSection {
  fs::path map, queries_from, world;
  // Real photos: a folder, a truth table, an optional rig, localized by a pipeline.
  fs::path images, truth, rig, pipeline;
  std::string truth_image = "image", truth_lat = "lat", truth_lon = "lon", truth_separator = ",";
  int count = 0;
  double radius_m = 0;
  bool optional = false;
  static void declare(Schema<DatasetSection>& s) {
    using T = DatasetSection;
    s.param("map", &T::map).doc("map raster (GeoTIFF, or an aero-vloc map_metadata.txt for photos); or give `world`");
    s.param("queries_from", &T::queries_from).doc("raster the query frames are rendered from (default: the map), "
                                                  "e.g. another year of the same place");
    s.param("world", &T::world).doc("a simulation config (skyfix simulate): its world is generated and used as the map");
    s.param("images", &T::images)
        .doc("real photos instead of rendered frames: a folder of images, localized on `map` by `pipeline`, "
             "scored against `truth` (EXIF focal length and XMP/EXIF height bring them to the map's scale, as "
             "skyfix locate does; without them, a scale search)");
    s.param("truth", &T::truth).doc("photos: a table with a row per photo: file name, latitude, longitude (WGS84)");
    s.param("truth_image", &T::truth_image).doc("photos: the truth table's file-name column");
    s.param("truth_lat", &T::truth_lat).doc("photos: the truth table's latitude column (degrees)");
    s.param("truth_lon", &T::truth_lon).doc("photos: the truth table's longitude column (degrees)");
    s.param("truth_separator", &T::truth_separator).doc("photos: the truth table's separator (\",\" or \" \")");
    s.param("rig", &T::rig).doc("photos: a rig file (skyfix rig format); its first camera's fx is the photos' focal "
                                "length in pixels, for photos without EXIF focal length");
    s.param("pipeline", &T::pipeline)
        .doc("photos: the pipeline of a cell (default: configs/vgps.toml, what skyfix locate runs); it needs nodes "
             "camera, features, map (tile_matcher) and fixes, and `scale` (ground_scale) when it has one");
    s.param("count", &T::count).min(0).doc("frames: photos, the first this many; rendered, this many instead of "
                                           "[queries] count (0: all photos, [queries] count)");
    s.param("radius_m", &T::radius_m).min(0).unit("m").doc("a fix within this of the truth is localized (0: [bench] "
                                                            "radius_m)");
    s.param("optional", &T::optional).doc("when a file is missing, skip this data set with a warning instead of failing");
  }
  void validate(std::vector<std::string>& problems) const {
    if (map.empty() == world.empty()) problems.push_back("give exactly one of `map` and `world`");
    if (!images.empty()) {
      if (truth.empty()) problems.push_back("`images` needs `truth`: a table of file name, lat, lon per photo");
      if (!world.empty() || !queries_from.empty())
        problems.push_back("`images` takes a `map` raster; `world` and `queries_from` are for rendered frames");
    }
  }
};

struct RotationSection : RotationOptions {
  bool enabled = true;
  std::vector<std::string> features{"sift", "orb", "akaze"};
  std::vector<std::string> datasets;
  static void declare(Schema<RotationSection>& s) {
    using T = RotationSection;
    s.param("enabled", &T::enabled).doc("run the rotation study (the swarm paper's table)");
    s.param("features", &T::features).doc(std::string(kStageDoc) + "; those of the study");
    s.param("datasets", &T::datasets).doc("data sets of the study (default: the matrix's)");
    RotationOptions::declare_fields(s);
  }
};

// [tile_matcher] sets every tile_matcher option except the three the matrix varies.
struct TileMatcherSection : TileMatcherOptions {
  static void declare(Schema<TileMatcherSection>& s) { TileMatcherOptions::declare_fields(s); }
  void validate(std::vector<std::string>& problems) const {
    const TileMatcherOptions d;
    if (mode != d.mode || matcher != d.matcher || filter != d.filter)
      problems.push_back("mode, matcher and filter are set by the bench ([matrix] matchers and filters; the search "
                         "is always global)");
  }
};

// [plugins] path: plugin directories searched before SKYFIX_PLUGIN_PATH, as in a pipeline config.
struct PluginsSection {
  std::vector<std::string> path;
  static void declare(Schema<PluginsSection>& s) {
    s.param("path", &PluginsSection::path)
        .doc("directories of plugin libraries, searched before SKYFIX_PLUGIN_PATH (relative to the config file)");
  }
};


inline const std::vector<std::string> kSections{"bench", "plugins", "matrix", "queries", "map", "tile_matcher", "rotation"};
inline const std::vector<std::string> kBuiltinMatchers{"bf", "flann", "naive"}, kBuiltinFilters{"ransac", "fgm", "fgm+ransac"};
bool is_bench_section(const std::string& name);
inline bool contains(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

struct BenchConfig {
  std::map<std::string, BenchFeatures> stages;  // by the text in [matrix] / [rotation] features
  std::map<std::string, CellStages> cell_stages;  // matchers and filters that are stages, by their text
  ParamMap tile_matcher_params;                 // [tile_matcher] as written (photo cells' `map` node)
  BenchSection bench;
  MatrixSection matrix;
  sim::QueryOptions queries;
  BenchMapOptions map;
  TileMatcherSection tile_matcher;
  RotationSection rotation;
  std::vector<std::pair<std::string, DatasetSection>> datasets;  // in first-use order
  std::map<std::string, SourceLocation> where;
};

// The [plugins] path of a bench config, resolved against its directory (read before the rest:
// the stages it names may come from these plugins). Problems are reported by load_bench.
std::vector<fs::path> bench_plugin_paths(const fs::path& file);

// Sections: the fixed ones, and one per data set (any other name). Problems go to `d`.
BenchConfig load_bench(const fs::path& file, const std::vector<std::string>& sets, Diagnostics& d);

}  // namespace skyfix::cli::bench
