// Every config that ships in configs/ states its kind and stays valid under its command, and
// each data-set config runs on its data.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "skyfix/core/config/config.h"
#include "skyfix/core/config/config_kind.h"
#include "skyfix/core/graph/executor.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/sensors/camera/camera_model.h"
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

// Every config file under configs/, in every folder.
std::vector<std::filesystem::path> all_configs() {
  std::vector<std::filesystem::path> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(kConfigs))
    if (e.path().extension() == ".toml") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::string stated_kind(const std::filesystem::path& f) {
  std::ifstream in(f);
  for (std::string line; std::getline(in, line);)
    if (line.rfind("kind = \"", 0) == 0) return line.substr(8, line.find('"', 8) - 8);
  return "";
}

std::unique_ptr<Graph> build(const std::filesystem::path& file, const std::vector<std::string>& sets, Diagnostics& d) {
  testing::ensure_plugins_loaded();
  GraphSpec spec = load_config(file, d);
  apply_overrides(spec, sets, d);
  return Graph::build(spec, NodeRegistry::global(), d);
}

// The lines of `skyfix validate` output that are errors other than an input that does not
// exist yet (a dataset the simulator or a mapping flight makes).
std::vector<std::string> errors_besides_missing_inputs(const std::string& output) {
  std::vector<std::string> out;
  std::istringstream in(output);
  for (std::string line; std::getline(in, line);)
    if (line.find(": error: ") != std::string::npos && line.find("does not exist") == std::string::npos)
      out.push_back(line);
  return out;
}

}  // namespace

// Every file says which command reads it (configs/README.md lists them).
TEST(Configs, EveryConfigStatesItsKind) {
  const auto files = all_configs();
  EXPECT_GE(files.size(), 40u);
  std::map<std::string, int> kinds;
  for (const auto& f : files) {
    Diagnostics d;
    const std::string k = config_kind_of(f, d);
    EXPECT_FALSE(d.has_errors()) << f << "\n" << d.str();
    EXPECT_EQ(stated_kind(f), k) << f << ": no `kind = \"...\"` line (the default, pipeline, must be stated too)";
    ++kinds[k];
  }
  for (const auto& k : config_kinds()) EXPECT_GT(kinds[k.name], 0) << "no config of kind " << k.name;
}

// configs/README.md names every file, under its kind.
TEST(Configs, TheReadmeListsEveryConfigUnderItsKind) {
  std::ifstream in(kConfigs / "README.md");
  std::string kind, line;
  std::map<std::string, std::string> listed;  // file -> the kind of its section
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) kind = line.substr(3, line.find(' ', 3) - 3);
    if (line.rfind("- `", 0) == 0) listed[line.substr(3, line.find('`', 3) - 3)] = kind;
  }
  for (const auto& f : all_configs()) {
    const std::string rel = std::filesystem::relative(f, kConfigs).string();
    ASSERT_TRUE(listed.count(rel)) << rel << " is not in configs/README.md";
    EXPECT_EQ(listed[rel], stated_kind(f)) << rel;
  }
}

// `skyfix validate` on each file checks it with its kind's command (a pipeline with the files
// it names, a job config with its command's loader, a swarm with every agent's graph): it
// passes, or names only inputs that the simulator or a mapping flight has not made yet.
TEST(Configs, SkyfixValidatePassesEveryConfigOrNamesOnlyMissingInputs) {
  int ok = 0;
  for (const auto& f : all_configs()) {
    const testing::ShellResult r = testing::run_shell(std::string(SKYFIX_BIN_DIR) + "/skyfix validate " + f.string());
    if (r.code == 0) {
      ++ok;
      EXPECT_NE(r.output.find(": ok ("), std::string::npos) << f << "\n" << r.output;
      continue;
    }
    const auto others = errors_besides_missing_inputs(r.output);
    EXPECT_TRUE(others.empty()) << f << "\n" << r.output;
    EXPECT_NE(r.output.find("does not exist"), std::string::npos) << f << "\n" << r.output;
  }
  EXPECT_GE(ok, 30);
}

// The loaders directly, by kind, so that a failure names the file and every problem.
TEST(Configs, EveryConfigLoadsWithTheLoaderOfItsKind) {
  for (const auto& f : all_configs()) {
    Diagnostics kd;
    const std::string kind = config_kind_of(f, kd);
    Diagnostics d;
    if (kind == "pipeline") {
      EXPECT_NE(build(f, {}, d), nullptr) << f << "\n" << d.str();
    } else if (kind == "georef") {
      load_georef(f, {}, d);
    } else if (kind == "db-prepare") {
      load_db_prepare(f, {}, d);
    } else if (kind == "simulate") {
      sim::load_simulation(f, {}, d);
    } else if (kind == "rig") {
      EXPECT_NO_THROW(load_rig_cameras(f)) << f;
    }  // bench and swarm: through `skyfix validate` above (they are the CLI's)
    EXPECT_FALSE(d.has_errors()) << f << "\n" << d.str();
  }
}

// A config given to another kind's command says what it is and which command reads it, and
// nothing else (its other keys would be noise).
TEST(Configs, AConfigOfAnotherKindNamesItsCommand) {
  Diagnostics d;
  sim::load_simulation(kConfigs / "georef.toml", {}, d);
  ASSERT_EQ(d.error_count(), 1) << d.str();
  EXPECT_NE(d.str().find("this is a georef config"), std::string::npos) << d.str();
  EXPECT_NE(d.str().find("`skyfix georef FILE`"), std::string::npos) << d.str();
  Diagnostics p;
  build(kConfigs / "sim" / "demo.toml", {}, p);
  ASSERT_EQ(p.error_count(), 1) << p.str();
  EXPECT_NE(p.str().find("read by `skyfix simulate FILE`"), std::string::npos) << p.str();
}

// With the swarm's mapping flight and views absent, `skyfix swarm --validate` names the files
// and the commands its config lists to make them.
TEST(Configs, ASwarmBeforeItsMappingFlightNamesTheCommandsThatMakeItsInputs) {
  if (std::filesystem::exists(kConfigs / "../out/swarm/ref.db")) GTEST_SKIP() << "the swarm's views exist here";
  const testing::ShellResult r = testing::run_shell(std::string(SKYFIX_BIN_DIR) + "/skyfix swarm --validate " +
                                                    (kConfigs / "swarm" / "zpath.toml").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("world.tif' does not exist"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("skyfix simulate configs/swarm/mapping.toml"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("skyfix db prepare configs/swarm/db_prepare.toml"), std::string::npos) << r.output;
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
