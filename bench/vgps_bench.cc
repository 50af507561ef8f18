// Visual GPS speed on one core: feature extraction and the tile matcher per 640x480 frame,
// in tracking and global mode (SIFT and ORB; per-frame latency = extract + localize), and
// global search time against map size, and one query against 28 reference views (the swarm
// paper's database).
//
//   taskset -c 0 build/bin/vgps_bench --benchmark_counters_tabular=true
//
// Frames come from a straight flight at 100 m over the default simulated world (2 km, 0.5 m,
// 225 tiles of 512 px); each tracking frame uses the previous fix as its prior, as in flight.
// The map-size curve uses worlds of 25, 100, 400 and 1600 tiles (256 px, 50% overlap, 500
// SIFT features per tile) and times localize_global alone, on rendered 256 px queries.
#include <benchmark/benchmark.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>

#include <map>

#include "skyfix/estimators/geometry/gradient_alignment.h"
#include "skyfix/estimators/localization/reference_views.h"
#include "skyfix/estimators/localization/tile_matcher.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/sim/query_frames.h"
#include "skyfix/sensors/sim/renderer.h"
#include "skyfix/sensors/sim/world.h"

namespace {

using namespace skyfix;

std::shared_ptr<const GeoRaster> default_world() {
  static auto w = std::make_shared<const GeoRaster>(sim::generate_world(sim::WorldOptions{}));
  return w;
}

std::shared_ptr<const MapDatabase> flight_map(const std::string& kind) {
  static std::map<std::string, std::shared_ptr<const MapDatabase>> cache;
  auto& db = cache[kind];
  if (!db) {
    MapBuildOptions b;
    b.features.kind = kind;  // tile images kept (the default): the dense check reads them
    db = std::make_shared<const MapDatabase>(build_map({{"world", *default_world()}}, b));
  }
  return db;
}

// 60 frames, 10 m apart heading north-east at 100 m, slowly yawing.
const std::vector<cv::Mat>& flight_frames() {
  static const std::vector<cv::Mat> frames = [] {
    auto cam = PinholeCamera::make(640, 480, 500, 500, 319.5, 239.5, {});
    const sim::Renderer r(default_world(), cam);
    std::vector<cv::Mat> out;
    for (int i = 0; i < 60; ++i) {
      sim::CameraPose p;
      p.position = Eigen::Vector3d(-300 + 7.0 * i, -300 + 7.0 * i, 100);
      const double yaw = geo::heading_deg_to_enu_yaw_rad(45 + 0.5 * i);
      p.q_world_camera = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                            Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())) *
                         sim::downward_camera_mount();
      out.push_back(r.render(p));
    }
    return out;
  }();
  return frames;
}

std::vector<msg::Features> flight_features(const std::string& kind) {
  FeatureOptions fo;
  fo.kind = kind;
  fo.n_features = 1500;
  const FeatureExtractor ex(fo);
  std::vector<msg::Features> out;
  for (const auto& f : flight_frames()) {
    out.push_back(ex.extract(f));
    out.back().image.pixels = f;  // as a camera node attaches it (the dense check reads it)
  }
  return out;
}

// Feature extraction alone, per 640x480 frame.
void extract(benchmark::State& state, const std::string& kind) {
  cv::setNumThreads(1);
  FeatureOptions fo;
  fo.kind = kind;
  fo.n_features = 1500;
  const FeatureExtractor ex(fo);
  const auto& frames = flight_frames();  // rendered before the clock starts
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(ex.extract(frames[i++ % frames.size()]));
}

// The tile matcher alone, per frame (features made beforehand).
void localize(benchmark::State& state, const std::string& kind, const std::string& mode) {
  cv::setNumThreads(1);
  auto db = flight_map(kind);
  const auto features = flight_features(kind);
  TileMatcherOptions o;
  o.mode = mode;
  TileMatcher m(db, o);
  std::size_t i = 0;
  double ok = 0, n = 0, tiles = 0, tracked = 0, dense = 0;
  for (auto _ : state) {
    const LocalizeResult r = m.localize(features[i % features.size()], 0.1 * static_cast<double>(i));
    ok += r.pose.status == msg::FixStatus::kOk;
    tiles += static_cast<double>(r.candidates.size());
    tracked += r.search == "tracking";
    dense += r.dense.ok;
    ++n, ++i;
  }
  state.counters["dense"] = dense / n;  // frames the dense check judged
  state.counters["ok_rate"] = ok / n;
  state.counters["tiles_verified"] = tiles / n;
  state.counters["tracked"] = tracked / n;
}

// The dense check alone (gradient_alignment.h), per call, on the first flight frame cropped to
// a side of range(0) px (640: the whole 640x480 frame), against the world raster (the cost does
// not depend on where the model puts the frame).
void BM_DenseCheck(benchmark::State& state) {
  cv::setNumThreads(1);
  const cv::Mat& frame = flight_frames().front();
  cv::Mat gray;
  cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
  const int side = static_cast<int>(state.range(0));
  if (side < gray.cols) gray = gray(cv::Rect(0, 0, side, std::min(side, gray.rows))).clone();
  cv::Mat map = default_world()->image();
  if (map.channels() == 3) cv::cvtColor(map, map, cv::COLOR_BGR2GRAY);
  const cv::Matx33d H(0.4, 0, 1500, 0, 0.4, 1500, 0, 0, 1);
  for (auto _ : state) benchmark::DoNotOptimize(gradient_alignment(gray, {}, map, {}, H));
}
BENCHMARK(BM_DenseCheck)->Arg(256)->Arg(640)->Unit(benchmark::kMillisecond);

void BM_ExtractSift(benchmark::State& s) { extract(s, "sift"); }
void BM_ExtractOrb(benchmark::State& s) { extract(s, "orb"); }
void BM_LocalizeSift_Tracking(benchmark::State& s) { localize(s, "sift", "recovery"); }
void BM_LocalizeSift_Global(benchmark::State& s) { localize(s, "sift", "global"); }
void BM_LocalizeOrb_Tracking(benchmark::State& s) { localize(s, "orb", "recovery"); }
void BM_LocalizeOrb_Global(benchmark::State& s) { localize(s, "orb", "global"); }
BENCHMARK(BM_ExtractSift)->Unit(benchmark::kMillisecond)->MinTime(3);
BENCHMARK(BM_ExtractOrb)->Unit(benchmark::kMillisecond)->MinTime(3);
BENCHMARK(BM_LocalizeSift_Tracking)->Unit(benchmark::kMillisecond)->MinTime(5);
BENCHMARK(BM_LocalizeSift_Global)->Unit(benchmark::kMillisecond)->MinTime(5);
BENCHMARK(BM_LocalizeOrb_Tracking)->Unit(benchmark::kMillisecond)->MinTime(5);
BENCHMARK(BM_LocalizeOrb_Global)->Unit(benchmark::kMillisecond)->MinTime(5);

// Global search against map size: k x k tiles of 256 px at 50% overlap.
void BM_GlobalSearchVsTiles(benchmark::State& state) {
  cv::setNumThreads(1);
  const int k = static_cast<int>(state.range(0));
  sim::WorldOptions wo;
  wo.size_px = 128 * (k + 1);
  wo.seed = 3;
  const double area = double(wo.size_px) * wo.size_px / (4096.0 * 4096.0);
  wo.fields = std::max(4, int(90 * area)), wo.roads = std::max(1, int(7 * area * 2)),
  wo.villages = std::max(1, int(6 * area * 2)), wo.lakes = std::max(1, int(3 * area)), wo.trees = int(9000 * area);
  const GeoRaster world = sim::generate_world(wo);
  MapBuildOptions b;
  b.tile_px = 256;
  b.features.n_features = 500;
  auto db = std::make_shared<const MapDatabase>(build_map({{"world", world}}, b));
  sim::QueryOptions qo;
  qo.count = 20;
  qo.seed = 9;
  const auto queries = sim::make_queries(world, qo);
  FeatureOptions fo;
  fo.n_features = 800;
  const FeatureExtractor ex(fo);
  std::vector<msg::Features> qf;
  for (const auto& q : queries) {
    qf.push_back(ex.extract(q.image));
    qf.back().image.pixels = q.image;
  }
  TileMatcherOptions o;
  o.mode = "global";
  TileMatcher m(db, o);
  std::size_t i = 0;
  double ok = 0, n = 0;
  for (auto _ : state) {
    ok += m.localize_global(qf[i++ % qf.size()]).pose.status == msg::FixStatus::kOk;
    ++n;
  }
  state.counters["tiles"] = static_cast<double>(db->tiles.size());
  state.counters["ok_rate"] = ok / n;
}
BENCHMARK(BM_GlobalSearchVsTiles)->Arg(5)->Arg(10)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond)->MinTime(3);

// The swarm paper's query: one frame against a database of 28 reference views (13.4 s single-
// threaded there). Views: a mapping flight at 250 m over the default world, two lines of 14
// photos 200 m apart along the benchmark flight's track, rendered, written and read back as
// `skyfix db prepare` reads photos. Queries: the flight's 60 frames at 100 m, global search
// every frame (no prior: the kidnapped case) and in tracking.
std::shared_ptr<const MapDatabase> reference_views_28() {
  static std::shared_ptr<const MapDatabase> db = [] {
    const auto dir = std::filesystem::temp_directory_path() / "skyfix_vgps_bench_views";
    std::filesystem::create_directories(dir);
    auto cam = PinholeCamera::make(640, 480, 500, 500, 319.5, 239.5, {});
    const sim::Renderer r(default_world(), cam);
    PlacedPhotos flight{{}, geo::LocalEnu({47.0, 9.0, 0.0}), flat_ground(0.0)};
    for (int line = 0; line < 2; ++line)
      for (int i = 0; i < 14; ++i) {
        const double off = line == 0 ? -100 : 100;  // across the 45 deg track
        sim::CameraPose p;
        p.position = Eigen::Vector3d(-330 + 35.0 * i + off / std::sqrt(2.0), -330 + 35.0 * i - off / std::sqrt(2.0), 250);
        const double yaw = geo::heading_deg_to_enu_yaw_rad(line == 0 ? 45 : 225);
        p.q_world_camera = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                              Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())) *
                           sim::downward_camera_mount();
        PlacedPhoto ph;
        ph.file = dir / ("view" + std::to_string(line * 14 + i) + ".png");
        cv::imwrite(ph.file.string(), r.render(p));
        ph.r.name = ph.file.filename().string();
        ph.size = {640, 480};
        ph.camera = cam;
        ph.pose.p_world = p.position;
        ph.pose.q_world_camera = p.q_world_camera;
        ph.footprint = ground_footprint(*cam, ph.pose, flight.ground);
        ph.r.positioned = true;
        ph.r.height_m = 250;
        ph.r.heading_from = "bench";
        flight.photos.push_back(ph);
      }
    MapBuildOptions b;
    return std::make_shared<const MapDatabase>(build_reference_views(flight, b, ReferenceViewOptions{}));
  }();
  return db;
}

void query_views(benchmark::State& state, const std::string& mode) {
  cv::setNumThreads(1);
  auto db = reference_views_28();
  const auto features = flight_features("sift");
  TileMatcherOptions o;
  o.mode = mode;
  TileMatcher m(db, o);
  std::size_t i = 0;
  double ok = 0, n = 0, tiles = 0;
  for (auto _ : state) {
    const LocalizeResult r = m.localize(features[i % features.size()], 0.1 * static_cast<double>(i));
    ok += r.pose.status == msg::FixStatus::kOk;
    tiles += static_cast<double>(r.candidates.size());
    ++n, ++i;
  }
  state.counters["views"] = static_cast<double>(db->tiles.size());
  state.counters["ok_rate"] = ok / n;
  state.counters["tiles_verified"] = tiles / n;
}
void BM_QueryAgainst28Views_Global(benchmark::State& s) { query_views(s, "global"); }
void BM_QueryAgainst28Views_Tracking(benchmark::State& s) { query_views(s, "recovery"); }
BENCHMARK(BM_QueryAgainst28Views_Global)->Unit(benchmark::kMillisecond)->MinTime(5);
BENCHMARK(BM_QueryAgainst28Views_Tracking)->Unit(benchmark::kMillisecond)->MinTime(5);

}  // namespace

BENCHMARK_MAIN();
