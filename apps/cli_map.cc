#include "skyfix/apps/cli_map.h"

#include <fmt/format.h>

#include <iostream>
#include <map>
#include <memory>
#include <vector>

#include "skyfix/apps/cli.h"
#include "skyfix/apps/progress.h"
#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/core/config/config.h"
#include "skyfix/core/graph/inline_node.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/estimators/localization/map_store.h"
#include "skyfix/estimators/localization/reference_views.h"
#include "skyfix/sensors/sim/query_frames.h"

namespace skyfix::cli {
namespace {

struct DbArgs {
  std::vector<std::string> maps, feature_sets;
  std::string out, features = "sift", file, near, shard;
  int tile = 512, n_features = 2000, threads = 0;
  double overlap = 0.5, radius = 100, map_sigma_m = NAN;
  GlobalIndexOptions index;
  bool rootsift = false, no_images = false, force = false, quiet = false, json = false;
};

struct IndexArgs {
  std::string file;
  GlobalIndexOptions o;
  bool quiet = false;
};

struct PrepareArgs {
  std::string config, images, rig, camera, track, out, features;
  std::vector<std::string> sets;
  bool force = false, quiet = false, json = false;
};

struct QueryArgs {
  std::string map, out;
  sim::QueryOptions o;
};

// One progress bar per stage of a long job ("tiles", "global index: words", ...), each line
// headed "PREFIX: STAGE"; silent when `quiet`.
std::function<void(const std::string&, int, int)> stage_progress(const std::string& prefix, bool quiet) {
  auto bars = std::make_shared<std::map<std::string, std::unique_ptr<Progress>>>();
  return [bars, prefix, quiet](const std::string& stage, int done, int total) {
    auto& bar = (*bars)[stage];
    if (!bar) bar = std::make_unique<Progress>(prefix + ": " + stage, quiet);
    (*bar)(done, total);
  };
}

int db_build(const DbArgs& a, const std::function<void()>& load_plugins) {
  try {
    load_plugins();
    MapBuildOptions o;
    o.tile_px = a.tile;
    o.overlap = a.overlap;
    // Any node type that emits Features, with --set parameters (plugins included).
    StageSpec stage;
    stage.type = a.features;
    const SourceLocation cmdline{"<command line>"};
    for (const std::string& kv : a.feature_sets) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0)
        throw Error("--set '" + kv + "': give key=value, a parameter of the --features node type (skyfix describe " +
                    a.features + ")");
      stage.params[trim(kv.substr(0, eq))] =
          ConfiguredParam{parse_value_text(trim(kv.substr(eq + 1))), {"<command line: --set " + kv + ">"}, {}};
    }
    if (a.rootsift) stage.params["rootsift"] = ConfiguredParam{true, cmdline, {}};
    FeatureStage checked(NodeRegistry::global(), stage, "db build --features");
    // --n-features for types with a feature count (its default too), unless --set gave one.
    if (checked.has_param("n_features") && !stage.params.count("n_features"))
      checked = checked.with("n_features", std::int64_t{a.n_features});
    o.stage = std::make_shared<const FeatureStage>(checked);
    o.keep_images = !a.no_images;
    o.threads = a.threads;
    o.map_sigma_m = a.map_sigma_m;
    Progress progress("db build: tiles", a.quiet || a.json);
    MapStoreWrite w;
    w.force = a.force;
    w.progress = std::ref(progress);
    w.index = a.index;
    w.index_progress = stage_progress("db build", a.quiet || a.json);
    if (!a.shard.empty()) {
      const auto kn = parse_shard(a.shard);
      if (!kn) {
        std::cerr << "skyfix db build: --shard '" << a.shard << "': give K/N, the K-th of N parts, 0 <= K < N\n";
        return kInvalid;
      }
      std::tie(w.shard, w.shards) = *kn;
    }
    // Read a window a tile at a time: a raster (or a VRT mosaic) larger than memory builds.
    const auto rasters = load_map_rasters(std::vector<std::filesystem::path>(a.maps.begin(), a.maps.end()), true);
    const MapStoreBuildReport r = build_map_store(rasters, o, a.out, w);
    if (a.json)
      std::cout << fmt::format("{{\"file\": \"{}\", \"tiles\": {}, \"reused\": {}, \"features\": {}}}\n", a.out, r.tiles,
                               r.reused, r.features);
    else if (!a.quiet)
      std::cerr << fmt::format("db build: wrote {} ({} tiles{}{}, {} features)\n", a.out, r.tiles,
                               w.shards > 1 ? fmt::format(": part {}; join the parts with skyfix db merge", a.shard) : "",
                               r.reused ? fmt::format(", {} resumed from an earlier run", r.reused) : "", r.features);
    return kOk;
  } catch (const ConfigError& e) {
    std::cerr << e.diagnostics().str();
    return kInvalid;
  } catch (const std::exception& e) {
    std::cerr << "skyfix db build: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

int db_prepare(const PrepareArgs& a, const std::function<void()>& load_plugins) {
  // The flags are overrides of the config's keys (or, without a config, the whole of it).
  std::vector<std::string> sets;
  auto flag = [&](const std::string& key, const std::string& v) {
    if (!v.empty()) sets.push_back(key + "=" + v);
  };
  flag("photos.path", a.images);
  flag("camera.rig", a.rig);
  flag("camera.name", a.camera);
  flag("track.path", a.track);
  flag("output.path", a.out);
  flag("views.features", a.features.empty() ? "" : "\"" + a.features + "\"");
  if (a.force) sets.push_back("output.force=true");
  sets.insert(sets.end(), a.sets.begin(), a.sets.end());
  Diagnostics d;
  const DbPrepareOptions o = load_db_prepare(a.config, sets, d);
  if (!d.items().empty()) std::cerr << d.str();
  if (d.has_errors()) {
    if (a.config.empty() && a.images.empty()) std::cerr << "skyfix db prepare: give --images DIR (or a config file)\n";
    return kInvalid;
  }
  try {
    load_plugins();
    const auto progress = stage_progress("db prepare", a.quiet || a.json);
    const DbPrepareReport r =
        run_db_prepare(o, [&](int done, int total, const std::string& stage) { progress(stage, done, total); });
    if (a.json) {
      std::cout << r.json() << "\n";
    } else if (!a.quiet) {
      for (const std::string& why : r.dropped) std::cerr << "  not a view: " << why << "\n";
      std::cerr << fmt::format("db prepare: wrote {} ({} views of {} photos{}, {} features)\n", r.file.string(),
                               r.store.tiles, r.photos,
                               r.store.reused ? fmt::format(", {} resumed from an earlier run", r.store.reused) : "",
                               r.store.features);
    }
    return kOk;
  } catch (const ConfigError& e) {
    std::cerr << e.diagnostics().str();
    return kInvalid;
  } catch (const std::exception& e) {
    std::cerr << "skyfix db prepare: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

int db_info(const DbArgs& a) {
  try {
    std::cout << describe_map_store(a.file);
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "skyfix db info: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

int db_index(const IndexArgs& a) {
  try {
    const double s = index_map_store(a.file, a.o, stage_progress("db index", a.quiet));
    if (!a.quiet) std::cerr << fmt::format("db index: {} indexed in {:.1f} s ({})\n", a.file, s, a.o.str());
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "skyfix db index: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

struct MergeArgs {
  std::vector<std::string> parts;
  std::string out;
  bool force = false, quiet = false;
};

int db_merge(const MergeArgs& a) {
  try {
    const std::vector<std::filesystem::path> parts(a.parts.begin(), a.parts.end());
    const MapStoreBuildReport r =
        merge_map_stores(parts, a.out, a.force, GlobalIndexOptions{}, stage_progress("db merge", a.quiet));
    if (!a.quiet)
      std::cerr << fmt::format("db merge: wrote {} ({} parts, {} tiles, {} features; global index in {:.1f} s)\n", a.out,
                               parts.size(), r.tiles, r.features, r.index_s);
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "skyfix db merge: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

int db_query(const DbArgs& a) {
  try {
    const auto comma = a.near.find(',');
    if (comma == std::string::npos) {
      std::cerr << "skyfix db query: --near takes LAT,LON (degrees)\n";
      return kInvalid;
    }
    const geo::LatLon p{std::stod(a.near.substr(0, comma)), std::stod(a.near.substr(comma + 1))};
    const auto store = MapStore::open(a.file);  // the header: no tile is read but those found
    const MapInfo& head = store->info();
    const geo::UtmCoord u = geo::to_utm(p, head.utm_zone);
    for (int id : query_map_store(a.file, u.easting_m - a.radius, u.northing_m - a.radius, u.easting_m + a.radius,
                                  u.northing_m + a.radius)) {
      const MapTile t = store->tile_header(id);
      const std::string source = t.source >= 0 && t.source < static_cast<int>(head.sources.size())
                                     ? head.sources[t.source].name : "?";
      std::cout << fmt::format("tile {} source {} rect {},{} {}x{} centre E {:.1f} N {:.1f}\n", id, source, t.rect.x,
                               t.rect.y, t.rect.width, t.rect.height, t.center_utm().x(), t.center_utm().y());
    }
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "skyfix db query: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

int make_query_frames(const QueryArgs& a) {
  try {
    const auto rasters = load_map_rasters(a.map);
    if (rasters.size() != 1) throw Error("queries: give one raster (a GeoTIFF), not a list");
    const auto q = sim::make_queries(rasters[0].raster, a.o);
    sim::write_queries(q, a.out);
    std::cerr << fmt::format("queries: wrote {} frames and truth.csv to {}\n", q.size(), a.out);
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "skyfix queries: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

}  // namespace

namespace {

CLI::App* add_db_build(CLI::App* db, DbArgs& a) {
  auto* build = db->add_subcommand("build", "tile a map and store every tile's georeference and features; resumable");
  build->add_option("--map", a.maps,
                    "any raster GDAL reads with a georeference (GeoTIFF, COG, VRT mosaic, GeoPackage, MBTiles; any "
                    "CRS or UTM zone), a folder of them, or aero-vloc map_metadata.txt; several (--map A --map B, or "
                    "--map A B) make one map of several years or sources, every tile searched. Read a window at a time")
      ->required();
  build->add_option("--out", a.out, "database file to write (an interrupted build resumes)")->required();
  build->add_option("--tile", a.tile, "tile size, px")->capture_default_str()->check(CLI::Range(64, 8192));
  build->add_option("--overlap", a.overlap, "tile overlap, fraction")->capture_default_str()->check(CLI::Range(0.0, 0.95));
  build->add_option("--features", a.features,
                    "the node type that makes the features: sift, orb, akaze, or any plugin's type that takes an Image "
                    "and emits Features (SKYFIX_PLUGIN_PATH); the database records it with its parameters")
      ->capture_default_str();
  build->add_option("--set", a.feature_sets, "a parameter of the --features node type, key=value (repeatable; "
                                             "skyfix describe TYPE lists them)");
  build->add_flag("--rootsift", a.rootsift, "RootSIFT descriptors (sift only; the same as --set rootsift=true)");
  build->add_option("--n-features", a.n_features, "features per tile (types with an n_features parameter)")
      ->capture_default_str()
      ->check(CLI::Range(10, 100000));
  build->add_flag("--no-images", a.no_images, "do not store tile pixels (smaller; match pictures show keypoints only)");
  build->add_option("--threads", a.threads, "worker threads (0: all cores)")->capture_default_str();
  build->add_option("--map-sigma-m", a.map_sigma_m,
                    "the map's absolute horizontal accuracy, 1-sigma, m (NAIP: 6 m at 95% = 2.45 m); stored, and "
                    "tile_matcher adds it to every fix's covariance (unset: 2.5 m there)")
      ->check(CLI::Range(0.0, 1000.0));
  build->add_option("--index-features", a.index.index_features,
                    "the global index: a tile's strongest features that index it (0: all; about a byte each in memory; "
                    "skyfix db index retrains it with other settings)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  build->add_option("--shard", a.shard,
                    "K/N: build only the K-th of N parts of the map (0 <= K < N; contiguous tile ids), for a job "
                    "array; join the parts with skyfix db merge (docs/maps.md)");
  build->add_flag("--force", a.force, "replace a database built with other settings");
  build->add_flag("-q,--quiet", a.quiet, "no progress or summary");
  build->add_flag("--json", a.json, "print the summary as one JSON object");
  return build;
}

CLI::App* add_db_prepare(CLI::App* db, PrepareArgs& p) {
  auto* prepare = db->add_subcommand(
      "prepare",
      "reference views from a mapping flight: select photos (blur, height, overlap), store each with its features and "
      "georeference in a tile database; resumable");
  prepare->add_option("config", p.config,
                      "db prepare config (sections photos, track, camera, ground, selection, views, output; skyfix "
                      "describe db-prepare); optional: the flags alone make one");
  prepare->add_option("--images", p.images,
                      "folder of photos with EXIF/XMP GPS and attitude, or a `skyfix simulate` dataset folder "
                      "(photos.path)");
  prepare->add_option("--rig", p.rig, "rig TOML with the camera's intrinsics (camera.rig); without: from EXIF");
  prepare->add_option("--camera", p.camera, "the rig's camera, when it has several (camera.name)");
  prepare->add_option("--track", p.track, "GNSS track (CSV, ULog, NMEA) for the exposures (track.path); without: EXIF GPS");
  prepare->add_option("--out", p.out, "database file to write (output.path; default out/ref.db)");
  prepare->add_option("--features", p.features, "feature stage, e.g. sift, orb, \"sift rootsift=true\" (views.features)");
  prepare->add_option("--set", p.sets, "override a key: section.key=value (repeatable)");
  prepare->add_flag("--force", p.force, "replace a database written with other settings");
  prepare->add_flag("-q,--quiet", p.quiet, "no progress or summary");
  prepare->add_flag("--json", p.json, "print the summary as one JSON object");
  return prepare;
}

CLI::App* add_db_index(CLI::App* db, IndexArgs& ia) {
  auto* index = db->add_subcommand(
      "index", "(re)train a database's global index: the vocabulary tree and each tile's words, which rank tiles for a "
               "global search without reading them (db build does this; use it on a database built before, or to "
               "try other settings)");
  index->add_option("file", ia.file, "database file")->required();
  index->add_option("--branching", ia.o.branching, "children per node of the vocabulary tree")
      ->capture_default_str()->check(CLI::Range(2, 256));
  index->add_option("--depth", ia.o.depth, "levels of the tree (branching^depth words)")
      ->capture_default_str()->check(CLI::Range(1, 8));
  index->add_option("--index-features", ia.o.index_features,
                    "a tile's strongest features that index it (0: all; memory is about a byte each)")
      ->capture_default_str()->check(CLI::Range(0, 100000));
  index->add_option("--train-descriptors", ia.o.train_descriptors, "descriptors the vocabulary is trained on")
      ->capture_default_str()->check(CLI::Range(16, 100000000));
  index->add_option("--train-tiles", ia.o.train_tiles, "tiles they are drawn from, spread over the map")
      ->capture_default_str()->check(CLI::Range(1, 100000000));
  index->add_flag("-q,--quiet", ia.quiet, "no progress or summary");
  return index;
}

CLI::App* add_db_merge(CLI::App* db, MergeArgs& ma) {
  auto* merge = db->add_subcommand("merge",
                                   "join the parts of a sharded build (db build --shard K/N) into one database and train "
                                   "its global index; the parts must be all N, complete, and built with the same settings");
  merge->add_option("parts", ma.parts, "part files (every K of K/N, any order)")->required();
  merge->add_option("--out", ma.out, "the merged database")->required();
  merge->add_flag("--force", ma.force, "replace --out when it exists");
  merge->add_flag("-q,--quiet", ma.quiet, "no progress or summary");
  return merge;
}

CLI::App* add_queries(CLI::App& app, QueryArgs& q) {
  auto* queries = app.add_subcommand("queries", "render test frames from a map raster, with ground truth (truth.csv)");
  queries->add_option("--map", q.map, "GeoTIFF to cut frames from")->required();
  queries->add_option("--out", q.out, "folder for NNNN.png and truth.csv")->required();
  queries->add_option("--count", q.o.count, "frames")->capture_default_str();
  queries->add_option("--size", q.o.size_px, "frame size, px")->capture_default_str();
  queries->add_option("--scale-min", q.o.scale_min, "map px per frame px, lowest")->capture_default_str();
  queries->add_option("--scale-max", q.o.scale_max, "map px per frame px, highest")->capture_default_str();
  queries->add_option("--tilt", q.o.tilt_deg, "tilt of the corner jitter, degrees")->capture_default_str();
  queries->add_option("--seed", q.o.seed, "names the set")->capture_default_str();
  queries->footer("The protocol of ../shared/data/naip-nd/README.md (sensors/sim/query_frames.h).");
  return queries;
}

}  // namespace

std::function<int()> add_map_commands(CLI::App& app, std::function<void()> load_plugins) {
  auto db_args = std::make_shared<DbArgs>();
  auto q_args = std::make_shared<QueryArgs>();
  auto p_args = std::make_shared<PrepareArgs>();
  auto i_args = std::make_shared<IndexArgs>();
  auto m_args = std::make_shared<MergeArgs>();
  auto& a = *db_args;
  auto* db = app.add_subcommand("db", "tile databases for map localization (SQLite, R*Tree)");
  db->require_subcommand(1);
  auto* build = add_db_build(db, a);
  auto* prepare = add_db_prepare(db, *p_args);
  auto* info = db->add_subcommand("info", "what a tile database holds");
  info->add_option("file", a.file, "database file")->required();
  auto* index = add_db_index(db, *i_args);
  auto* merge = add_db_merge(db, *m_args);
  auto* query = db->add_subcommand("query", "tiles near a point, from the R*Tree");
  query->add_option("file", a.file, "database file")->required();
  query->add_option("--near", a.near, "LAT,LON in degrees")->required();
  query->add_option("--radius", a.radius, "metres")->capture_default_str();

  auto* queries = add_queries(app, *q_args);

  return [=]() -> int {
    if (build->parsed()) return db_build(*db_args, load_plugins);
    if (prepare->parsed()) return db_prepare(*p_args, load_plugins);
    if (info->parsed()) return db_info(*db_args);
    if (index->parsed()) return db_index(*i_args);
    if (merge->parsed()) return db_merge(*m_args);
    if (query->parsed()) return db_query(*db_args);
    if (queries->parsed()) return make_query_frames(*q_args);
    return -1;
  };
}

}  // namespace skyfix::cli
