#include "skyfix/apps/cli_bench.h"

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

namespace skyfix::cli {
namespace {

namespace fs = std::filesystem;

const char* const kStageDoc =
    "feature stages, each a node type that takes an Image and emits Features: a name (sift, orb, akaze, a plugin's "
    "type; rootsift is sift rootsift=true), stage text (\"sift n_features=1000\") or an inline table ({ type = "
    "\"sift\", rootsift = true }); n_features is set per use ([map] map_features, query_features)";
const std::vector<std::string> kMetrics{"rate", "false_fixes", "error", "inlier_ratio", "time"};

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

// The [plugins] path of a bench config, resolved against its directory (read before the rest:
// the stages it names may come from these plugins). Problems are reported by load_bench.
std::vector<fs::path> bench_plugin_paths(const fs::path& file) {
  std::vector<fs::path> out;
  try {
    const toml::table t = toml::parse_file(file.string());
    if (const auto* a = t["plugins"]["path"].as_array())
      for (const auto& e : *a)
        if (const auto* str = e.as_string()) {
          const fs::path p = str->get();
          out.push_back(p.is_absolute() ? p : (file.parent_path() / p).lexically_normal());
        }
  } catch (const std::exception&) {
  }
  return out;
}

const std::vector<std::string> kSections{"bench", "plugins", "matrix", "queries", "map", "tile_matcher", "rotation"};
bool is_bench_section(const std::string& name) {
  return std::find(kSections.begin(), kSections.end(), name) != kSections.end();
}

const std::vector<std::string> kBuiltinMatchers{"bf", "flann", "naive"}, kBuiltinFilters{"ransac", "fgm", "fgm+ransac"};
bool contains(const std::vector<std::string>& v, const std::string& x) { return std::find(v.begin(), v.end(), x) != v.end(); }
template <class T>
struct Tag {
  using type = T;
};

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

// Sections: the fixed ones, and one per data set (any other name).
BenchConfig load_bench(const fs::path& file, const std::vector<std::string>& sets, Diagnostics& d) {
  BenchConfig c;
  std::vector<std::string> allowed = kSections;
  try {
    for (auto&& [k, v] : toml::parse_file(file.string()))
      if (!is_bench_section(std::string(k.str()))) allowed.emplace_back(k.str());
  } catch (const toml::parse_error&) {
    // load_sections reports it with its location
  } catch (const std::exception& e) {
    d.error({file.string()}, e.what());
    return c;
  }
  if (!fs::exists(file)) {
    d.error({file.string()}, "no such file");
    return c;
  }
  const auto all = load_sections(file, allowed, sets, d, &c.where);
  bind_section(all, c.where, "bench", c.bench, d);
  PluginsSection plugins;
  bind_section(all, c.where, "plugins", plugins, d);
  bind_section(all, c.where, "matrix", c.matrix, d);
  bind_section(all, c.where, "queries", c.queries, d);
  bind_section(all, c.where, "map", c.map, d);
  bind_section(all, c.where, "tile_matcher", c.tile_matcher, d);
  if (all.count("tile_matcher")) c.tile_matcher_params = all.at("tile_matcher");
  bind_section(all, c.where, "rotation", c.rotation, d);
  const SourceLocation matrix_at = c.where.count("matrix") ? c.where["matrix"] : SourceLocation{file.string()};
  if (all.count("matrix") && all.at("matrix").count("datasets")) {
    // The data set names even when another [matrix] key is wrong, so that their checks still run.
    Diagnostics ignored;
    MatrixSection names;
    bind_section({{"matrix", {{"datasets", all.at("matrix").at("datasets")}}}}, c.where, "matrix", names, ignored);
    c.matrix.datasets = names.datasets;
  }
  if (c.matrix.datasets.empty()) d.error(matrix_at, "[matrix]: `datasets` names no data set (e.g. datasets = [\"synthetic\"])");
  // Feature stages: every name checked against the node types (plugins included) now, before
  // any data set is loaded.
  // Where a key was written (else its section, else the file), for its stages' messages.
  auto key_where = [&](const char* section, const char* key) {
    if (all.count(section) && all.at(section).count(key)) return all.at(section).at(key).where;
    return c.where.count(section) ? c.where[section] : SourceLocation{file.string()};
  };
  // One stage of kind S (FeatureStage, MatcherStage, FilterStage) from its text; its problems
  // are reported at the key that named it, and null is returned.
  auto make_stage = [&](auto tag, const char* section, const char* key, const std::string& text) {
    using S = typename decltype(tag)::type;
    const SourceLocation at = key_where(section, key);
    try {
      return std::make_shared<const S>(NodeRegistry::global(), StageSpec::parse(text, at),
                                       std::string("[") + section + "] " + key, at);
    } catch (const ConfigError& e) {
      for (const auto& item : e.diagnostics().items()) d.error(item.where.file.empty() ? at : item.where, item.message);
      return std::shared_ptr<const S>();
    }
  };
  for (const std::string& text : c.matrix.matchers)
    if (!contains(kBuiltinMatchers, text))
      if (auto s = make_stage(Tag<MatcherStage>{}, "matrix", "matchers", text)) c.cell_stages[text].matcher = s;
  for (const std::string& text : c.matrix.filters)
    if (!contains(kBuiltinFilters, text))
      if (auto s = make_stage(Tag<FilterStage>{}, "matrix", "filters", text)) c.cell_stages[text].filter = s;
  for (const auto& [section, list] : {std::pair<const char*, const std::vector<std::string>*>{"matrix", &c.matrix.features},
                                      {"rotation", &c.rotation.features}})
    for (const std::string& text : *list)
      if (!c.stages.count(text))
        if (auto s = make_stage(Tag<FeatureStage>{}, section, "features", text == "rootsift" ? "sift rootsift=true" : text))
          c.stages.emplace(text, stage_features(*s, text));
  if (c.rotation.datasets.empty()) c.rotation.datasets = c.matrix.datasets;
  std::vector<std::string> used = c.matrix.datasets;
  for (const auto& r : c.rotation.datasets)
    if (std::find(used.begin(), used.end(), r) == used.end()) used.push_back(r);
  for (const auto& name : used) {
    if (is_bench_section(name)) {
      d.error(matrix_at, "data set name '" + name + "' is a section of the bench itself; pick another name");
      continue;
    }
    if (!all.count(name)) {
      std::vector<std::string> present;
      for (const auto& [k, v] : all)
        if (!is_bench_section(k)) present.push_back(k);
      d.error(matrix_at, "data set '" + name + "' has no [" + name + "] section" + did_you_mean(name, present));
      continue;
    }
    DatasetSection ds;
    bind_section(all, c.where, name, ds, d);
    c.datasets.emplace_back(name, ds);
  }
  // Sections not named in the lists are data sets too, defined for --set: checked, not run.
  for (const auto& [k, v] : all)
    if (!is_bench_section(k) && std::find(used.begin(), used.end(), k) == used.end()) {
      DatasetSection ds;
      bind_section(all, c.where, k, ds, d);
    }
  return c;
}

// A real-photo data set: the photos' truth, in the map's UTM zone.
struct PhotoSet {
  DatasetSection section;
  std::map<std::string, geo::LatLon> truth;  // by file name
};

struct LoadedDataset {
  BenchDataset data;
  std::shared_ptr<GeoRaster> source;  // the query raster
  std::optional<PhotoSet> photos;     // set: a real-photo data set (data.queries empty)
  double radius_m = 0;                // a fix within this of the truth is localized
};

std::string missing_file(const DatasetSection& ds) {
  for (const fs::path& p : {ds.map, ds.queries_from, ds.world, ds.images, ds.truth, ds.rig, ds.pipeline})
    if (!p.empty() && !fs::exists(p)) return p.string();
  return "";
}

PhotoSet load_photos(const std::string& name, const DatasetSection& ds) {
  if (ds.truth_separator.size() != 1)
    throw Error("data set '" + name + "': truth_separator is one character (\",\" or \" \")");
  const CsvTable t = CsvTable::read(ds.truth, ds.truth_separator[0]);
  const int img = t.require_column(ds.truth_image), lat = t.require_column(ds.truth_lat),
            lon = t.require_column(ds.truth_lon);
  PhotoSet p;
  p.section = ds;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const auto la = t.number(r, lat), lo = t.number(r, lon);
    if (!la || !lo) throw Error(ds.truth.string() + ": row " + std::to_string(r + 2) + ": no latitude or longitude");
    p.truth[fs::path(t.cell(r, img)).filename().string()] = {*la, *lo};
  }
  if (p.truth.empty()) throw Error(ds.truth.string() + ": no rows");
  return p;
}

LoadedDataset load_dataset(const std::string& name, const DatasetSection& ds, sim::QueryOptions q, double radius_m) {
  if (!ds.images.empty()) {
    LoadedDataset l;
    l.data.name = name;
    l.photos = load_photos(name, ds);
    l.radius_m = ds.radius_m > 0 ? ds.radius_m : radius_m;
    return l;
  }
  if (ds.count > 0) q.count = ds.count;
  std::vector<NamedRaster> map;
  if (!ds.world.empty()) {
    Diagnostics d;
    const sim::SimulationOptions so = sim::load_simulation(ds.world, {}, d);
    if (d.has_errors()) throw Error(d.str());
    if (!so.map.path.empty())
      map.push_back({so.map.path.filename().string(), GeoRaster::load(so.map.path)});
    else
      map.push_back({"world of " + ds.world.filename().string(), sim::generate_world(so.world)});
  } else {
    map.push_back({ds.map.filename().string(), GeoRaster::load(ds.map)});
  }
  LoadedDataset l;
  l.source = std::make_shared<GeoRaster>(ds.queries_from.empty() ? map.front().raster : GeoRaster::load(ds.queries_from));
  l.data = make_bench_dataset(name, std::move(map), *l.source, q);
  l.radius_m = ds.radius_m > 0 ? ds.radius_m : radius_m;
  return l;
}

// scripts/plot_bench.py: $SKYFIX_PLOT_SCRIPT, installed beside this binary, or in the source
// tree this binary was built from.
fs::path plot_script() {
  if (const char* env = std::getenv("SKYFIX_PLOT_SCRIPT"); env && *env) return env;
  std::error_code ec;
  const fs::path exe = fs::canonical("/proc/self/exe", ec);
  std::vector<fs::path> tries;
  if (!ec) tries.push_back(exe.parent_path() / "../share/skyfix/scripts/plot_bench.py");
  tries.push_back(fs::path(SKYFIX_SOURCE_DIR) / "scripts/plot_bench.py");
  for (const fs::path& p : tries)
    if (fs::exists(p)) return fs::weakly_canonical(p);
  return {};
}

std::string python() {
  if (const char* env = std::getenv("SKYFIX_PYTHON"); env && *env) return env;
  return fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";  // Debian's, with python3-matplotlib
}

std::string shell_quote(const std::string& s) {
  std::string o = "'";
  for (char ch : s) o += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return o + "'";
}

std::string machine_line() {
  std::ifstream cpu("/proc/cpuinfo");
  std::string line, model = "unknown CPU";
  while (std::getline(cpu, line))
    if (line.rfind("model name", 0) == 0) {
      model = trim(line.substr(line.find(':') + 1));
      break;
    }
  return fmt::format("{}, {} logical CPUs", model, std::thread::hardware_concurrency());
}

std::atomic<bool> g_bench_stop{false};

std::string file_stem_of(std::string s) {
  for (char& ch : s)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '.') ch = '_';
  return s;
}

// One cell on real photos, as a pipeline through the engine: the data set's pipeline (what
// skyfix locate runs) with the cell's feature stage in the `features` node and its matcher and
// filter in `map`, global search. Its fixes are kept in `fixes_csv`.
CellResult run_photo_cell(const PhotoSet& ps, const std::string& dataset, const BenchFeatures& features,
                          const std::string& matcher, const std::string& filter, const BenchConfig& c,
                          double radius_m, const fs::path& fixes_csv) {
  const DatasetSection& ds = ps.section;
  const std::string pipeline = ds.pipeline.empty() ? shipped_config("vgps.toml") : ds.pipeline.string();
  if (pipeline.empty()) throw Error("data set '" + dataset + "': cannot find configs/vgps.toml; set `pipeline`");
  if (!features.stage) throw Error("photo data sets take feature stages");
  Diagnostics d;
  fs::create_directories(fixes_csv.parent_path());
  GraphSpec spec = load_config(pipeline, d);
  std::vector<std::string> sets{"camera.path=" + ds.images.string(), "map.path=" + ds.map.string(),
                                "fixes.path=" + fixes_csv.string(), "map.mode=global",
                                "map.map_features=" + std::to_string(c.map.map_features),
                                "map.overlap=" + format_value(ParamValue{c.map.overlap})};
  // Built-in names are tile_matcher's options; stages go in its matcher_stage / filter_stage.
  const bool matcher_is_stage = !contains(kBuiltinMatchers, matcher), filter_is_stage = !contains(kBuiltinFilters, filter);
  if (spec.find("scale")) sets.push_back("scale.map=" + ds.map.string());
  if (ds.count > 0) sets.push_back("camera.max_frames=" + std::to_string(ds.count));
  if (!ds.rig.empty()) {
    const auto cams = load_rig_cameras(ds.rig);
    if (cams.empty()) throw Error(ds.rig.string() + ": no camera");
    sets.push_back(fmt::format("camera.focal_px={}", cams.begin()->second->fx()));
  }
  apply_overrides(spec, sets, d);
  NodeSpec* f = spec.find("features");
  NodeSpec* m = spec.find("map");
  if (!f || !m || !spec.find("camera") || !spec.find("fixes"))
    throw Error(pipeline + ": a bench pipeline needs nodes camera, features, map and fixes");
  f->type = features.stage->type();
  f->params = features.stage->spec().params;
  if (features.stage->has_param("n_features"))
    f->params["n_features"] = ConfiguredParam{std::int64_t{c.map.query_features}, {}, {}};
  for (const auto& [k, v] : c.tile_matcher_params) m->params[k] = v;
  m->params[matcher_is_stage ? "matcher_stage" : "matcher"] = ConfiguredParam{matcher, {}, {}};
  m->params[filter_is_stage ? "filter_stage" : "filter"] = ConfiguredParam{filter, {}, {}};
  auto g = Graph::build(spec, NodeRegistry::global(), d);
  if (!g) throw Error("data set '" + dataset + "': " + d.str());
  RunOptions opt;
  opt.measure_latency = true;
  opt.stop = &g_bench_stop;
  const RunStats stats = run_graph(*g, opt);

  CellResult r;
  r.dataset = dataset, r.features = features.label, r.matcher = matcher, r.filter = filter;
  const CsvTable fixes = CsvTable::read(fixes_csv);
  const int img = fixes.require_column("image"), st = fixes.require_column("status"), lat = fixes.require_column("lat"),
            lon = fixes.require_column("lon");
  // Each photo's truth and fix in the truth's own UTM zone (photos may lie far apart: a
  // negative example elsewhere); a fix that cannot be expressed there is far off: a false fix.
  std::vector<std::pair<double, double>> truth_en;
  for (std::size_t i = 0; i < fixes.rows(); ++i) {
    const std::string name = fs::path(fixes.cell(i, img)).filename().string();
    const auto t = ps.truth.find(name);
    if (t == ps.truth.end())
      throw Error("data set '" + dataset + "': photo " + name + " has no row in " + ds.truth.string());
    const auto tu = geo::to_utm(t->second);
    truth_en.emplace_back(tu.easting_m, tu.northing_m);
    msg::PoseEstimate p;
    const std::string status = fixes.cell(i, st);
    p.status = status == "ok" ? msg::FixStatus::kOk : status == "lost" ? msg::FixStatus::kLost : msg::FixStatus::kRejected;
    const auto la = fixes.number(i, lat), lo = fixes.number(i, lon);
    if (p.status == msg::FixStatus::kOk && (!la || !lo)) p.status = msg::FixStatus::kRejected;  // no position
    if (p.status == msg::FixStatus::kOk) {
      try {
        const auto u = geo::to_utm({*la, *lo}, tu.zone);
        p.east_m = u.easting_m, p.north_m = u.northing_m;
      } catch (const std::exception&) {
        p.east_m = tu.easting_m + 1e7, p.north_m = tu.northing_m;
      }
    }
    r.fixes.push_back(p);
  }
  r.score = score_fixes(r.fixes, truth_en, radius_m);
  for (const auto& n : stats.nodes) {
    if (n.calls == 0) continue;
    // The first photo's call tiles a raster map (tile_px = 0: sized from its footprint).
    const double first_ms = n.max_us / 1000;
    if (n.name == "features") r.extract_ms = n.total_ms / n.calls;
    if (n.name == "map") {
      r.map_build_s = first_ms / 1000;
      r.ms_per_frame = n.calls > 1 ? (n.total_ms - first_ms) / (n.calls - 1) : n.total_ms;
    }
  }
  return r;  // no inlier ratio: the pipeline's fixes carry inlier counts, not the tentative matches
}

struct BenchArgs {
  std::string config, output;
  std::vector<std::string> sets;
  int jobs = 0;
  bool quiet = false, json = false, no_plots = false;
};

extern "C" void on_bench_sigint(int) {
  if (g_bench_stop.exchange(true)) _exit(kInterrupted);  // second Ctrl-C: leave now
  const char msg[] = "\nskyfix bench: stopping after the running cells (Ctrl-C again to quit at once)\n";
  ssize_t r = write(STDERR_FILENO, msg, sizeof msg - 1);
  (void)r;
}

int run_bench(const BenchArgs& a, const std::function<void(const std::vector<fs::path>&)>& load_plugins) {
  load_plugins(bench_plugin_paths(a.config));
  Diagnostics d;
  BenchConfig c = load_bench(a.config, a.sets, d);
  if (!d.items().empty()) std::cerr << d.str();
  if (d.has_errors()) {
    std::cerr << fmt::format("{}: {} error{}\n", a.config, d.error_count(), d.error_count() == 1 ? "" : "s");
    return kInvalid;
  }
  const int jobs = a.jobs > 0 ? a.jobs : c.bench.jobs;
  const fs::path out = a.output.empty() ? c.bench.output : fs::path(a.output);
  std::mutex say_mu;
  auto say = [&](const std::string& s) {
    if (a.quiet) return;
    std::lock_guard<std::mutex> lock(say_mu);
    std::cerr << s << "\n";
  };
  const auto t_start = std::chrono::steady_clock::now();
  try {
    fs::create_directories(out);
    // Data sets: loaded (and worlds generated) one after another.
    std::map<std::string, LoadedDataset> loaded;
    std::vector<std::string> skipped;
    for (const auto& [name, ds] : c.datasets) {
      if (const std::string m = missing_file(ds); !m.empty()) {
        const std::string msg = fmt::format("data set '{}': {} not found", name, m);
        if (!ds.optional)
          throw Error(msg + " (fix the path, or --set " + name + ".map=PATH, or mark the data set optional = true)");
        std::cerr << "skyfix bench: warning: " << msg << "; skipped (point it elsewhere with --set " << name
                  << ".map=PATH)\n";
        skipped.push_back(name);
        continue;
      }
      say(fmt::format("bench: data set '{}': {}", name, !ds.images.empty() ? "reading the truth of its photos" : ds.world.empty() ? "loading the map" : "generating the world"));
      loaded.emplace(name, load_dataset(name, ds, c.queries, c.bench.radius_m));
    }
    // Photo cells run pipelines, whose own progress lines (info) would drown the bench's:
    // warnings and errors only, unless a more verbose level was asked for (--log-level debug).
    struct LevelGuard {
      bool on = false;
      ~LevelGuard() {
        if (on) logger().set_level(spdlog::level::info);
      }
    } level_guard;
    for (const auto& [name, l] : loaded)
      if (l.photos && logger().level() == spdlog::level::info) {
        logger().set_level(spdlog::level::warn);
        level_guard.on = true;
      }
    // Cells, grouped by (data set, feature kind): the group builds the map database once.
    struct Group {
      const LoadedDataset* ds;
      std::string kind;
      std::vector<std::pair<std::string, std::string>> cells;  // matcher, filter
      std::size_t first = 0;                                    // index of its first cell
    };
    std::vector<Group> groups;
    std::size_t n_cells = 0;
    for (const auto& name : c.matrix.datasets) {
      if (!loaded.count(name)) continue;
      for (const auto& kind : c.matrix.features) {
        Group g{&loaded.at(name), kind, {}, n_cells};
        for (const auto& m : c.matrix.matchers) {
          if (m == "naive") {
            // The naive approach matches rendered frames, which are at the map's scale; photos
            // need the pipeline's ground_scale first (not part of it).
            if (!g.ds->photos) g.cells.emplace_back(m, "ransac");
            continue;
          }
          for (const auto& f : c.matrix.filters) g.cells.emplace_back(m, f);
        }
        n_cells += g.cells.size();
        groups.push_back(std::move(g));
      }
    }
    struct RotationTask {
      const LoadedDataset* ds;
      std::string kind;
    };
    std::vector<RotationTask> rot_tasks;
    if (c.rotation.enabled)
      for (const auto& name : c.rotation.datasets)
        if (loaded.count(name) && !loaded.at(name).photos)  // the study renders its frames
          for (const auto& kind : c.rotation.features) rot_tasks.push_back({&loaded.at(name), kind});

    const bool naive = std::find(c.matrix.matchers.begin(), c.matrix.matchers.end(), "naive") != c.matrix.matchers.end();
    std::vector<CellResult> cells(n_cells);
    std::vector<std::vector<RotationResult>> rotation(rot_tasks.size());
    const std::size_t n_tasks = groups.size() + rot_tasks.size();
    const int cv_threads = cv::getNumThreads();
    if (jobs > 1) cv::setNumThreads(1);
    ensure_gdal_registered();  // before the workers decode images (GDAL's first registration is not thread-safe)
    std::atomic<std::size_t> next{0}, done_cells{0};
    std::atomic<bool> failed{false};
    std::string error;
    g_bench_stop = false;
    std::signal(SIGINT, on_bench_sigint);
    std::signal(SIGTERM, on_bench_sigint);
    auto stopped = [&] { return failed || g_bench_stop; };
    auto worker = [&]() {
      for (std::size_t t; !stopped() && (t = next++) < n_tasks;) {
        try {
          if (t < groups.size() && groups[t].ds->photos) {
            const Group& g = groups[t];
            for (std::size_t k = 0; k < g.cells.size() && !stopped(); ++k) {
              const fs::path fixes = out / "fixes" /
                                     file_stem_of(g.ds->data.name + "_" + g.kind + "_" + g.cells[k].first + "_" +
                                                  g.cells[k].second + ".csv");
              CellResult r = run_photo_cell(*g.ds->photos, g.ds->data.name, c.stages.at(g.kind), g.cells[k].first,
                                            g.cells[k].second, c, g.ds->radius_m, fixes);
              if (g_bench_stop) break;  // an interrupted pipeline: not a result
              say(fmt::format("bench: [{}/{}] {}: {}: {}, {:.1f} ms/frame (fixes: {})", ++done_cells, n_cells,
                              r.dataset, cell_label(r), to_string(r.score), r.ms_per_frame, fixes.string()));
              cells[g.first + k] = std::move(r);
            }
          } else if (t < groups.size()) {
            const Group& g = groups[t];
            const FeatureSet fs = prepare_features(g.ds->data, c.stages.at(g.kind), c.map, naive);
            say(fmt::format("bench: {} {}: map of {} tiles in {:.1f} s, {:.1f} ms features per frame", g.ds->data.name,
                            g.kind, fs.db->tiles.size(), fs.map_build_s, fs.extract_ms));
            for (std::size_t k = 0; k < g.cells.size() && !stopped(); ++k) {
              CellStages st;
              if (c.cell_stages.count(g.cells[k].first)) st.matcher = c.cell_stages.at(g.cells[k].first).matcher;
              if (c.cell_stages.count(g.cells[k].second)) st.filter = c.cell_stages.at(g.cells[k].second).filter;
              CellResult r = run_cell(g.ds->data, fs, g.cells[k].first, g.cells[k].second, c.tile_matcher,
                                      g.ds->radius_m, st);
              say(fmt::format("bench: [{}/{}] {}: {}: {}, inlier ratio {:.2f}, {:.1f} ms/frame", ++done_cells, n_cells,
                              r.dataset, cell_label(r), to_string(r.score), r.inlier_ratio, r.ms_per_frame));
              cells[g.first + k] = std::move(r);
            }
          } else {
            const RotationTask& rt = rot_tasks[t - groups.size()];
            const auto& ds = rt.ds->data;
            rotation[t - groups.size()] =
                rotation_study(ds.name, ds.map.front().raster, *rt.ds->source, c.queries, c.stages.at(rt.kind), c.rotation);
            std::string line;
            for (const auto& r : rotation[t - groups.size()])
              line += fmt::format(" {:.0f}°:{:.0f}%", r.angle_deg, 100 * r.matching_rate());
            say(fmt::format("bench: rotation {} {}:{}", ds.name, rt.kind, line));
          }
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(say_mu);
          if (!failed.exchange(true)) error = e.what();
        }
      }
    };
    std::vector<std::thread> pool;
    for (int i = 0; i < std::max(1, std::min<int>(jobs, static_cast<int>(n_tasks))); ++i) pool.emplace_back(worker);
    for (auto& th : pool) th.join();
    cv::setNumThreads(cv_threads);
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    if (failed || g_bench_stop) {
      // Keep what finished: a long run's cells are not lost to one failing cell, or to Ctrl-C.
      std::vector<CellResult> finished;
      for (const auto& cell : cells)
        if (!cell.dataset.empty()) finished.push_back(cell);
      if (!finished.empty()) {
        write_cells_csv(finished, out / "results.partial.csv");
        std::cerr << fmt::format("skyfix bench: {} of {} cells finished, written to {}\n", finished.size(), n_cells,
                                 (out / "results.partial.csv").string());
      }
      if (failed) throw Error(error);
      std::cerr << "skyfix bench: stopped (Ctrl-C)\n";
      return kInterrupted;
    }

    std::vector<RotationResult> rot;
    for (auto& r : rotation) rot.insert(rot.end(), r.begin(), r.end());
    write_cells_csv(cells, out / "results.csv");
    write_rotation_csv(rot, out / "rotation.csv");
    const std::string json = bench_json(cells, rot);
    std::ofstream(out / "results.json") << json;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    {
      std::ofstream md(out / "results.md");
      const auto& q = c.queries;
      std::time_t now = std::time(nullptr);
      char date[32];
      std::strftime(date, sizeof date, "%Y-%m-%d", std::localtime(&now));
      md << "# skyfix bench " << a.config << "\n\n"
         << fmt::format("{}; {}; {} job{}, OpenCV threads {}; {:.0f} s in all.\n\n", date, machine_line(), jobs,
                        jobs == 1 ? "" : "s", jobs > 1 ? 1 : cv_threads, wall)
         << fmt::format("Queries: {} frames of {} px per data set (seed {}), heading {:g}-{:g}°, scale {:g}-{:g}, "
                        "tilt {:g}°; map tiles {} px at {:g} overlap, {} features per tile, {} per frame; localized "
                        "within {:g} m; global search, no prior.\n\n",
                        q.count, q.size_px, q.seed, q.yaw_min_deg, q.yaw_max_deg, q.scale_min, q.scale_max,
                        q.tilt_deg, c.map.tile_px, c.map.overlap, c.map.map_features, c.map.query_features,
                        c.bench.radius_m);
      for (const auto& [name, l] : loaded)
        if (l.photos)
          md << fmt::format("Photos: data set '{}', {} (truth {}, localized within {:g} m), through {} with each cell's "
                            "feature stage, matcher and filter, global search; fixes per cell in fixes/. The naive "
                            "approach and the rotation study take rendered frames only.\n\n",
                            name, l.photos->section.images.string(), l.photos->section.truth.string(), l.radius_m,
                            l.photos->section.pipeline.empty() ? "configs/vgps.toml" : l.photos->section.pipeline.string());
      for (const auto& s : skipped) md << "Skipped: data set '" << s << "' (a file is missing).\n\n";
      md << cells_markdown(cells, c.bench.metrics);
      if (!rot.empty())
        md << fmt::format("## Rotation\n\n{} places per angle, {} features per frame, ratio {:g}, correct within "
                          "{:g} px.\n\n",
                          c.rotation.count, c.rotation.n_features, c.rotation.ratio, c.rotation.threshold_px)
           << rotation_markdown(rot);
    }
    std::vector<std::string> plots;
    if (c.bench.plots && !a.no_plots) {
      const fs::path script = plot_script();
      if (script.empty()) {
        std::cerr << "skyfix bench: warning: scripts/plot_bench.py not found (set SKYFIX_PLOT_SCRIPT); no plots\n";
      } else {
        const std::string cmd = shell_quote(python()) + " " + shell_quote(script.string()) + " " +
                                shell_quote(out.string()) + (a.quiet ? " >/dev/null" : " >&2");
        if (std::system(cmd.c_str()) != 0)
          std::cerr << "skyfix bench: warning: the plots failed (" << cmd
                    << "); the tables are written. Debian: apt-get install python3-matplotlib\n";
        else
          for (const char* p : {"rate", "error", "time", "inlier_ratio", "rotation"})
            if (fs::exists(out / "plots" / (std::string(p) + ".png"))) plots.push_back((out / "plots" / p).string() + ".png");
      }
    }
    if (a.json)
      std::cout << json;
    else if (!a.quiet)
      std::cerr << fmt::format("bench: {} cells, {} rotation rows in {:.0f} s; wrote {}/results.csv, results.md, "
                               "results.json, rotation.csv{}\n",
                               cells.size(), rot.size(), wall, out.string(), plots.empty() ? "" : " and plots/*.png");
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "skyfix bench: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

}  // namespace

std::vector<std::pair<std::string, std::vector<ParamSpec>>> bench_schema() {
  return {{"bench", Schema<BenchSection>::get().specs()},
          {"plugins", Schema<PluginsSection>::get().specs()},
          {"matrix", Schema<MatrixSection>::get().specs()},
          {"queries", Schema<sim::QueryOptions>::get().specs()},
          {"map", Schema<BenchMapOptions>::get().specs()},
          {"tile_matcher", Schema<TileMatcherSection>::get().specs()},
          {"rotation", Schema<RotationSection>::get().specs()},
          {"dataset", Schema<DatasetSection>::get().specs()}};
}

std::function<int()> add_bench_command(CLI::App& app,
                                       std::function<void(const std::vector<std::filesystem::path>&)> load_plugins) {
  auto a = std::make_shared<BenchArgs>();
  auto* bench = app.add_subcommand("bench", "compare features, matchers and filters on data sets: tables and plots");
  bench->add_option("config", a->config, "bench TOML file (see `skyfix describe bench`, configs/bench/)")->required();
  bench->add_option("--set", a->sets, "override a setting: section.key=value (repeatable)");
  bench->add_option("-j,--jobs", a->jobs, "cells in parallel (default: [bench] jobs)")->check(CLI::Range(1, 256));
  bench->add_option("-o,--output", a->output, "output folder (default: [bench] output)");
  bench->add_flag("-q,--quiet", a->quiet, "no progress or summary (warnings and errors still)");
  bench->add_flag("--json", a->json, "print the results as JSON on stdout (also written as results.json)");
  bench->add_flag("--no-plots", a->no_plots, "skip the PNG plots");
  bench->fallthrough();
  return [bench, a, load_plugins]() { return *bench ? run_bench(*a, load_plugins) : -1; };
}

}  // namespace skyfix::cli
