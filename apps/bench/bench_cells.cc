#include "skyfix/apps/bench/bench_cells.h"

#include <fmt/format.h>
#include <opencv2/core.hpp>

#include <mutex>
#include <thread>

namespace skyfix::cli::bench {

std::atomic<bool> g_bench_stop{false};

std::string missing_file(const DatasetSection& ds) {
  for (const fs::path& p : {ds.map, ds.queries_from, ds.world, ds.images, ds.truth, ds.rig, ds.pipeline})
    if (!p.empty() && !fs::exists(p)) return p.string();
  return "";
}

namespace {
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

}  // namespace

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

namespace {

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

}  // namespace

CellPlan plan_cells(const BenchConfig& c, const std::map<std::string, LoadedDataset>& loaded) {
  CellPlan plan;
  for (const auto& name : c.matrix.datasets) {
    if (!loaded.count(name)) continue;
    for (const auto& kind : c.matrix.features) {
      CellGroup g{&loaded.at(name), kind, {}, plan.cells};
      for (const auto& m : c.matrix.matchers) {
        if (m == "naive") {
          // The naive approach matches rendered frames, which are at the map's scale; photos
          // need the pipeline's ground_scale first (not part of it).
          if (!g.ds->photos) g.cells.emplace_back(m, "ransac");
          continue;
        }
        for (const auto& f : c.matrix.filters) g.cells.emplace_back(m, f);
      }
      plan.cells += g.cells.size();
      plan.groups.push_back(std::move(g));
    }
  }
  if (c.rotation.enabled)
    for (const auto& name : c.rotation.datasets)
      if (loaded.count(name) && !loaded.at(name).photos)  // the study renders its frames
        for (const auto& kind : c.rotation.features) plan.rotations.push_back({&loaded.at(name), kind});
  return plan;
}

namespace {

// The tasks of one run, shared by its workers.
class CellRunner {
 public:
  CellRunner(const CellPlan& plan, const BenchConfig& c, const fs::path& out,
             const std::function<void(const std::string&)>& say)
      : plan_(plan), c_(c), out_(out), say_(say),
        naive_(std::find(c.matrix.matchers.begin(), c.matrix.matchers.end(), "naive") != c.matrix.matchers.end()) {
    run_.cells.resize(plan.cells);
    run_.rotation.resize(plan.rotations.size());
  }

  void work() {
    for (std::size_t t; !stopped() && (t = next_++) < plan_.tasks();) {
      try {
        if (t < plan_.groups.size() && plan_.groups[t].ds->photos)
          photo_group(plan_.groups[t]);
        else if (t < plan_.groups.size())
          rendered_group(plan_.groups[t]);
        else
          rotation(t - plan_.groups.size());
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mu_);
        if (!failed_.exchange(true)) run_.error = e.what();
      }
    }
  }
  CellRun result() {
    run_.failed = failed_;
    return std::move(run_);
  }

 private:
  bool stopped() const { return failed_ || g_bench_stop; }

  void photo_group(const CellGroup& g) {
    for (std::size_t k = 0; k < g.cells.size() && !stopped(); ++k) {
      const fs::path fixes = out_ / "fixes" /
                             file_stem_of(g.ds->data.name + "_" + g.kind + "_" + g.cells[k].first + "_" +
                                          g.cells[k].second + ".csv");
      CellResult r = run_photo_cell(*g.ds->photos, g.ds->data.name, c_.stages.at(g.kind), g.cells[k].first,
                                    g.cells[k].second, c_, g.ds->radius_m, fixes);
      if (g_bench_stop) break;  // an interrupted pipeline: not a result
      say_(fmt::format("bench: [{}/{}] {}: {}: {}, {:.1f} ms/frame (fixes: {})", ++done_, plan_.cells, r.dataset,
                       cell_label(r), to_string(r.score), r.ms_per_frame, fixes.string()));
      run_.cells[g.first + k] = std::move(r);
    }
  }

  void rendered_group(const CellGroup& g) {
    const FeatureSet fs = prepare_features(g.ds->data, c_.stages.at(g.kind), c_.map, naive_);
    say_(fmt::format("bench: {} {}: map of {} tiles in {:.1f} s, {:.1f} ms features per frame", g.ds->data.name,
                     g.kind, fs.db->tiles.size(), fs.map_build_s, fs.extract_ms));
    for (std::size_t k = 0; k < g.cells.size() && !stopped(); ++k) {
      CellStages st;
      if (c_.cell_stages.count(g.cells[k].first)) st.matcher = c_.cell_stages.at(g.cells[k].first).matcher;
      if (c_.cell_stages.count(g.cells[k].second)) st.filter = c_.cell_stages.at(g.cells[k].second).filter;
      CellResult r =
          run_cell(g.ds->data, fs, g.cells[k].first, g.cells[k].second, c_.tile_matcher, g.ds->radius_m, st);
      say_(fmt::format("bench: [{}/{}] {}: {}: {}, inlier ratio {:.2f}, {:.1f} ms/frame", ++done_, plan_.cells,
                       r.dataset, cell_label(r), to_string(r.score), r.inlier_ratio, r.ms_per_frame));
      run_.cells[g.first + k] = std::move(r);
    }
  }

  void rotation(std::size_t i) {
    const RotationTask& rt = plan_.rotations[i];
    const auto& ds = rt.ds->data;
    run_.rotation[i] =
        rotation_study(ds.name, ds.map.front().raster, *rt.ds->source, c_.queries, c_.stages.at(rt.kind), c_.rotation);
    std::string line;
    for (const auto& r : run_.rotation[i]) line += fmt::format(" {:.0f}°:{:.0f}%", r.angle_deg, 100 * r.matching_rate());
    say_(fmt::format("bench: rotation {} {}:{}", ds.name, rt.kind, line));
  }

  const CellPlan& plan_;
  const BenchConfig& c_;
  const fs::path& out_;
  const std::function<void(const std::string&)>& say_;
  const bool naive_;
  CellRun run_;
  std::atomic<std::size_t> next_{0}, done_{0};
  std::atomic<bool> failed_{false};
  std::mutex mu_;
};

}  // namespace

CellRun run_cells(const CellPlan& plan, const BenchConfig& c, const fs::path& out, int jobs,
                  const std::function<void(const std::string&)>& say) {
  const int cv_threads = cv::getNumThreads();
  if (jobs > 1) cv::setNumThreads(1);
  ensure_gdal_registered();  // before the workers decode images (GDAL's first registration is not thread-safe)
  CellRunner runner(plan, c, out, say);
  std::vector<std::thread> pool;
  for (int i = 0; i < std::max(1, std::min<int>(jobs, static_cast<int>(plan.tasks()))); ++i)
    pool.emplace_back([&runner] { runner.work(); });
  for (auto& th : pool) th.join();
  cv::setNumThreads(cv_threads);
  return runner.result();
}

}  // namespace skyfix::cli::bench
