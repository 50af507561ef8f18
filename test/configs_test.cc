// Every config that ships in configs/ stays valid, and each data-set config runs on its data.
#include <gtest/gtest.h>

#include "skyfix/core/config/config.h"
#include "skyfix/core/graph/executor.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/sim/simulator.h"
#include "skyfix/estimators/georef/georef_job.h"
#include "skyfix/estimators/localization/reference_views.h"
#include "skyfix/test/kit/data.h"
#include "skyfix/test/kit/node_runner.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

const std::filesystem::path kConfigs = std::filesystem::path(SKYFIX_SOURCE_DIR) / "configs";

std::vector<std::filesystem::path> tomls(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".toml") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::unique_ptr<Graph> build(const std::filesystem::path& file, const std::vector<std::string>& sets, Diagnostics& d) {
  testing::ensure_plugins_loaded();
  GraphSpec spec = load_config(file, d);
  apply_overrides(spec, sets, d);
  return Graph::build(spec, NodeRegistry::global(), d);
}

// `skyfix georef` job configs (configs/georef.toml, configs/data/*-georef.toml).
bool is_georef_config(const std::filesystem::path& f) {
  return f.stem() == "georef" || f.stem().string().find("-georef") != std::string::npos;
}

// `skyfix db prepare` job configs (configs/db_prepare.toml, configs/data/*-views.toml).
bool is_db_prepare_config(const std::filesystem::path& f) {
  return f.stem() == "db_prepare" || f.stem().string().find("-views") != std::string::npos;
}

}  // namespace

TEST(Configs, EveryPipelineConfigValidates) {
  int n = 0;
  for (const auto& dir : {kConfigs, kConfigs / "data", kConfigs / "ground"})
    for (const auto& f : tomls(dir)) {
      if (is_georef_config(f) || is_db_prepare_config(f)) continue;  // batch jobs, not pipelines: see below
      Diagnostics d;
      EXPECT_NE(build(f, {}, d), nullptr) << f << "\n" << d.str();
      ++n;
    }
  EXPECT_GE(n, 8);
}

TEST(Configs, EveryGeorefConfigLoads) {
  int n = 0;
  for (const auto& dir : {kConfigs, kConfigs / "data"})
    for (const auto& f : tomls(dir)) {
      if (!is_georef_config(f)) continue;
      Diagnostics d;
      load_georef(f, {}, d);
      EXPECT_FALSE(d.has_errors()) << f << "\n" << d.str();
      ++n;
    }
  EXPECT_GE(n, 3);
}

TEST(Configs, EveryDbPrepareConfigLoads) {
  int n = 0;
  for (const auto& dir : {kConfigs, kConfigs / "data"})
    for (const auto& f : tomls(dir)) {
      if (!is_db_prepare_config(f)) continue;
      Diagnostics d;
      load_db_prepare(f, {}, d);
      EXPECT_FALSE(d.has_errors()) << f << "\n" << d.str();
      ++n;
    }
  EXPECT_GE(n, 2);
}

TEST(Configs, EverySimulationConfigLoads) {
  int n = 0;
  for (const auto& f : tomls(kConfigs / "sim")) {
    Diagnostics d;
    sim::load_simulation(f, {}, d);
    EXPECT_FALSE(d.has_errors()) << f << "\n" << d.str();
    ++n;
  }
  EXPECT_GE(n, 5);
}

// configs/swarm: the agents' pipelines, the world's simulation, its views, and the swarms,
// each checked as `skyfix swarm --validate` checks it (every agent's graph as it would run).
TEST(Configs, EverySwarmConfigLoads) {
  const auto dir = kConfigs / "swarm";
  for (const char* agent : {"leader.toml", "follower.toml"}) {
    Diagnostics d;
    EXPECT_NE(build(dir / agent, {}, d), nullptr) << agent << "\n" << d.str();
  }
  Diagnostics ds;
  sim::load_simulation(dir / "mapping.toml", {}, ds);
  EXPECT_FALSE(ds.has_errors()) << ds.str();
  Diagnostics dp;
  load_db_prepare(dir / "db_prepare.toml", {}, dp);
  EXPECT_FALSE(dp.has_errors()) << dp.str();
  for (const char* swarm : {"zpath.toml", "three.toml"}) {
    const testing::ShellResult r =
        testing::run_shell(std::string(SKYFIX_BIN_DIR) + "/skyfix swarm --validate " + (dir / swarm).string());
    EXPECT_EQ(r.code, 0) << swarm << "\n" << r.output;
  }
}

// One data set, its config, and the rows each output must have (from the data set's README).
struct DataRun {
  const char* data;
  const char* config;
  std::vector<std::pair<const char*, std::size_t>> rows;
};

TEST(Configs, EveryDataSetRunsThroughItsConfig) {
  const std::vector<DataRun> runs = {
      {"brighton-beach", "brighton-beach", {{"geotags.csv", 18}, {"gimbal_attitude.csv", 18}, {"height.csv", 18}}},
      {"seneca", "seneca", {{"geotags.csv", 60}, {"airframe_attitude.csv", 60}, {"height.csv", 60}}},
      {"caliterra", "caliterra", {{"geotags.csv", 75}, {"frames.csv", 75}}},
      {"px4-ulog", "px4-ulog", {{"imu.csv", 1298}, {"gnss.csv", 32}, {"attitude.csv", 1298}}},
      {"drone-tracking", "drone-tracking", {{"cam0_labels.csv", 33875}}},
      {"aero-vloc", "aero-vloc", {{"queries.csv", 2}}},
      {"opencv-aero", "opencv-aero", {{"images.csv", 2}}},
  };
  int ran = 0;
  for (const auto& r : runs) {
    SCOPED_TRACE(r.config);
    const auto data = testing::shared_data(r.data);
    if (!data) {
      std::printf("skipping %s: data set not found\n", r.data);
      continue;
    }
    testing::TempDir out(std::string("cfg_") + r.config);
    // Point the config at $SKYFIX_DATA and write into a temporary folder.
    Diagnostics d;
    GraphSpec spec = load_config(kConfigs / "data" / (std::string(r.config) + ".toml"), d);
    std::vector<std::string> sets;
    for (auto& n : spec.nodes) {
      auto it = n.params.find("path");
      if (it == n.params.end()) continue;
      const std::string p = std::get<std::string>(it->second.value);
      const auto at = p.find("shared/data/");
      if (at != std::string::npos) sets.push_back(n.name + ".path=" + (data->parent_path() / p.substr(at + 12)).string());
      else sets.push_back(n.name + ".path=" + (out.path() / std::filesystem::path(p).filename()).string());
    }
    apply_overrides(spec, sets, d);
    testing::ensure_plugins_loaded();
    auto g = Graph::build(spec, NodeRegistry::global(), d);
    ASSERT_NE(g, nullptr) << d.str();
    run_graph(*g);
    for (const auto& [file, rows] : r.rows) EXPECT_EQ(CsvTable::read(out / file).rows(), rows) << file;
    ++ran;
  }
  if (ran == 0) GTEST_SKIP() << "no shared data sets found";
}

TEST(Configs, DatasetSourceReadsWhatTheSimulatorWrote) {
  testing::TempDir dir("dsrc");
  sim::SimulationOptions o;
  o.world.size_px = 1024;
  o.world.gsd_m = 1;
  o.flight.plan = "hover";
  o.flight.hover_s = 10;
  o.camera.rate_hz = 5;
  o.output.path = dir.path() / "ds";
  const auto sum = sim::simulate(o);
  testing::NodeRunner r("type = \"dataset\"\npath = \"" + (dir.path() / "ds").string() + "\"");
  r.run();
  EXPECT_EQ(static_cast<int>(r.outputs("image").size()), sum.frames);
  EXPECT_EQ(static_cast<int>(r.outputs("imu").size()), sum.imu_samples);
  EXPECT_EQ(static_cast<int>(r.outputs("gnss").size()), sum.gnss_fixes);
  EXPECT_EQ(r.outputs("truth").size(), r.outputs("truth_attitude").size());
  EXPECT_EQ(r.outputs("image")[0].get<msg::Image>().camera_id, "down");
  EXPECT_EQ(r.outputs("image")[0].get<msg::Image>().pixels.cols, 640);
  // Hovering 100 m above the map centre: truth is the centre's UTM position, 100 m up.
  const auto& t = r.outputs("truth")[0].get<msg::PoseEstimate>();
  EXPECT_EQ(t.utm_zone, 32);
  EXPECT_NEAR(t.lat_deg, 47.0, 1e-6);
  EXPECT_NEAR(t.alt_m, 400 + 100, 1e-6);
  EXPECT_EQ(r.node_stats().drops.size(), 0u);
}

}  // namespace skyfix
