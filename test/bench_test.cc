// `skyfix bench` as users run it: a small synthetic matrix end to end (tables, plots, JSON),
// the same numbers with parallel cells, config errors. (The shipped config on naip-nd:
// vgps_data_test, BenchData.*.)
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "skyfix/sensors/io/csv.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

const std::string kSkyfix = std::string(SKYFIX_BIN_DIR) + "/skyfix";

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// CSV rows as column -> value maps.
std::vector<std::map<std::string, std::string>> read_rows(const fs::path& p) {
  const CsvTable t = CsvTable::read(p);
  std::vector<std::map<std::string, std::string>> rows(t.rows());
  for (std::size_t r = 0; r < t.rows(); ++r)
    for (std::size_t c = 0; c < t.header().size(); ++c) rows[r][t.header()[c]] = t.cell(r, static_cast<int>(c));
  return rows;
}

const std::map<std::string, std::string>* find_cell(const std::vector<std::map<std::string, std::string>>& rows,
                                                    const std::string& features, const std::string& matcher,
                                                    const std::string& filter) {
  for (const auto& r : rows)
    if (r.at("features") == features && r.at("matcher") == matcher && r.at("filter") == filter) return &r;
  return nullptr;
}

bool is_png(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  return in && std::string(sig + 1, 3) == "PNG" && fs::file_size(p) > 2000;
}

// A 512 m world, SIFT and ORB, bf and naive, three rotation angles.
void write_small_bench(TempDir& dir) {
  dir.write("world.toml", R"([world]
seed = 3
size_px = 1024
fields = 12
roads = 2
villages = 2
lakes = 1
trees = 600
)");
  dir.write("bench.toml", R"([bench]
output = "out"

[matrix]
features = ["sift", "orb"]
matchers = ["bf", "naive"]
filters = ["ransac"]
datasets = ["small"]

[queries]
count = 6

[map]
tile_px = 256
map_features = 500
query_features = 500

[rotation]
features = ["sift", "orb"]
angles_deg = [0, 90, 180]
count = 4

[small]
world = "world.toml"
)");
}

TEST(Bench, SmallSyntheticMatrixWritesTablesPlotsAndJson) {
  TempDir dir("bench_small");
  write_small_bench(dir);
  const fs::path d = dir.path();
  // stdout to a file (the JSON), stderr (progress) to the result.
  const auto r = testing::run_shell("(" + kSkyfix + " bench " + (d / "bench.toml").string() + " --jobs 2 --json > " +
                                    (d / "stdout.json").string() + ")");
  ASSERT_EQ(r.code, 0) << r.output;
  // Progress: one line per cell, numbered, on stderr.
  EXPECT_NE(r.output.find("[4/4]"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rotation small sift"), std::string::npos) << r.output;

  const auto cells = read_rows(d / "out" / "results.csv");
  ASSERT_EQ(cells.size(), 4u);  // 2 features x (bf + ransac, naive)
  for (const auto& [f, m, flt] : {std::tuple<const char*, const char*, const char*>{"sift", "bf", "ransac"},
                                  {"sift", "naive", "ransac"}, {"orb", "bf", "ransac"}, {"orb", "naive", "ransac"}})
    EXPECT_NE(find_cell(cells, f, m, flt), nullptr) << f << " " << m;
  // Same-world frames: the tile matcher with SIFT finds every one, none falsely.
  const auto* sift = find_cell(cells, "sift", "bf", "ransac");
  ASSERT_NE(sift, nullptr);
  EXPECT_EQ(sift->at("frames"), "6");
  EXPECT_EQ(sift->at("localized"), "6");
  EXPECT_EQ(sift->at("false_fixes"), "0");
  EXPECT_LT(std::stod(sift->at("median_m")), 0.5);
  EXPECT_GT(std::stod(sift->at("inlier_ratio")), 0.3);
  EXPECT_GT(std::stod(sift->at("ms_per_frame")), 0);

  const auto rot = read_rows(d / "out" / "rotation.csv");
  ASSERT_EQ(rot.size(), 6u);  // 2 features x 3 angles
  for (const auto& row : rot) {
    EXPECT_EQ(row.at("frames"), "4");
    if (row.at("features") == "sift") {
      EXPECT_GT(std::stod(row.at("matching_rate")), 0.8) << row.at("angle_deg");
    }
  }

  const std::string md = slurp(d / "out" / "results.md");
  EXPECT_NE(md.find("**small**"), std::string::npos);
  EXPECT_NE(md.find("| sift + bf + ransac | 6/6 | 100.0% |"), std::string::npos) << md;
  EXPECT_NE(md.find("## Rotation"), std::string::npos);
  EXPECT_NE(md.find("| 90° |"), std::string::npos);
  for (const char* p : {"rate", "error", "time", "inlier_ratio", "rotation"})
    EXPECT_TRUE(is_png(d / "out" / "plots" / (std::string(p) + ".png"))) << p;

  const std::string json = slurp(d / "stdout.json");
  EXPECT_EQ(json, slurp(d / "out" / "results.json"));
  EXPECT_EQ(json.front(), '{');
  EXPECT_NE(json.find("\"cells\": ["), std::string::npos);
  EXPECT_NE(json.find("\"features\": \"orb\", \"matcher\": \"naive\""), std::string::npos) << json;
}

TEST(Bench, ParallelCellsGiveTheSameResultsAsOneJobAndQuietPrintsNothing) {
  TempDir dir("bench_jobs");
  write_small_bench(dir);
  const fs::path d = dir.path();
  const std::string base = kSkyfix + " bench " + (d / "bench.toml").string() + " --no-plots --set rotation.enabled=false";
  const auto one = testing::run_shell(base + " -q -j 1 -o " + (d / "one").string());
  ASSERT_EQ(one.code, 0) << one.output;
  EXPECT_EQ(one.output, "");
  const auto two = testing::run_shell(base + " -q -j 2 -o " + (d / "two").string());
  ASSERT_EQ(two.code, 0) << two.output;
  EXPECT_FALSE(fs::exists(d / "one" / "plots"));
  const auto a = read_rows(d / "one" / "results.csv"), b = read_rows(d / "two" / "results.csv");
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (const char* col : {"features", "matcher", "filter", "localized", "false_fixes", "median_m", "p90_m", "modelled",
                            "inlier_ratio"})
      EXPECT_EQ(a[i].at(col), b[i].at(col)) << "row " << i << " " << col;
}

TEST(Bench, ConfigErrorsNameFileLineAndTheFix) {
  TempDir dir("bench_errors");
  dir.write("bad.toml", R"([matrix]
featurs = ["sift"]
datasets = ["smal"]

[small]
map = "nowhere.tif"
)");
  const auto r = testing::run_shell(kSkyfix + " bench " + (dir.path() / "bad.toml").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("bad.toml:2:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("did you mean 'features'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("data set 'smal' has no [smal] section; did you mean 'small'"), std::string::npos)
      << r.output;

  dir.write("missing.toml", R"([matrix]
datasets = ["small"]
[small]
map = "nowhere.tif"
)");
  const auto m = testing::run_shell(kSkyfix + " bench " + (dir.path() / "missing.toml").string());
  EXPECT_EQ(m.code, 1) << m.output;
  EXPECT_NE(m.output.find("nowhere.tif not found"), std::string::npos) << m.output;
  EXPECT_NE(m.output.find("optional = true"), std::string::npos) << m.output;

  const auto o = testing::run_shell(kSkyfix + " bench " + (dir.path() / "missing.toml").string() +
                                    " --set small.optional=true --no-plots -o " + (dir.path() / "o").string());
  EXPECT_EQ(o.code, 0) << o.output;
  EXPECT_NE(o.output.find("warning: data set 'small'"), std::string::npos) << o.output;
  EXPECT_NE(slurp(dir.path() / "o" / "results.md").find("Skipped: data set 'small'"), std::string::npos);

  dir.write("both.toml", R"([matrix]
datasets = ["small"]
[small]
map = "a.tif"
world = "w.toml"
[tile_matcher]
filter = "fgm"
)");
  const auto b = testing::run_shell(kSkyfix + " bench " + (dir.path() / "both.toml").string());
  EXPECT_EQ(b.code, 2) << b.output;
  EXPECT_NE(b.output.find("give exactly one of `map` and `world`"), std::string::npos) << b.output;
  EXPECT_NE(b.output.find("set by the bench"), std::string::npos) << b.output;
}

// Feature stages are node types with parameters, checked like config nodes before any work.
TEST(Bench, FeatureStagesThatAreNotFeatureNodeTypesAreRefusedAtValidation) {
  TempDir dir("bench_stages");
  dir.write("bad.toml", R"([matrix]
features = ["sift", "matcher", "sfit", { type = "sift", n_feature = 5 }]
datasets = ["small"]
[small]
map = "nowhere.tif"
)");
  const auto r = testing::run_shell(kSkyfix + " bench " + (dir.path() / "bad.toml").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("bad.toml:2:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("node type 'matcher' does not fit a feature stage: it takes query (Features), train "
                          "(Features) and emits matches (Matches)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("[matrix] features: unknown node type 'sfit'; did you mean 'sift'?"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("unknown parameter 'n_feature'"), std::string::npos) << r.output;
}

// A stage with parameters is a row of its own, next to the same type with its defaults.
TEST(Bench, AStageWithParametersIsARowOfItsOwn) {
  TempDir dir("bench_stage_rows");
  write_small_bench(dir);
  const fs::path d = dir.path();
  const auto r = testing::run_shell(kSkyfix + " bench " + (d / "bench.toml").string() +
                                    " -q --no-plots --set rotation.enabled=false --set 'matrix.matchers=[\"bf\"]'"
                                    " --set 'matrix.features=[\"orb\", \"orb fast_threshold=10\"]'");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto cells = read_rows(d / "out" / "results.csv");
  ASSERT_EQ(cells.size(), 2u);
  const auto* plain = find_cell(cells, "orb", "bf", "ransac");
  const auto* tuned = find_cell(cells, "orb fast_threshold=10", "bf", "ransac");
  ASSERT_TRUE(plain && tuned);
  EXPECT_GE(std::stoi(tuned->at("localized")), 5);
  EXPECT_EQ(tuned->at("false_fixes"), "0");
  EXPECT_NE(slurp(d / "out" / "results.md").find("orb fast_threshold=10 + bf + ransac"), std::string::npos);
}

// A data set of photos with a truth table (here the simulator's frames, written as files):
// each cell runs the localization pipeline through the engine, its fixes kept per cell.
TEST(Bench, PhotoDataSetRunsThePipelineAndScoresItsFixesAgainstTheTruthTable) {
  TempDir dir("bench_photos");
  dir.write("sim.toml", "[world]\nsize_px = 1024\n[flight]\nplan = \"hover\"\nhover_s = 1\n[camera]\nrate_hz = 1\n"
                        "[output]\npath = \"ds\"\n");
  ASSERT_EQ(testing::run_shell(kSkyfix + " simulate -q " + (dir / "sim.toml").string()).code, 0);
  const auto q = testing::run_shell(kSkyfix + " queries --map " + (dir / "ds" / "world.tif").string() + " --out " +
                                    (dir / "photos").string() + " --count 5 --size 320 --scale-min 0.9 --scale-max 1.1");
  ASSERT_EQ(q.code, 0) << q.output;
  dir.write("bench.toml", R"([bench]
output = "out"
[matrix]
features = ["sift", "orb"]
matchers = ["bf", "naive"]
filters = ["ransac"]
datasets = ["photos"]
[photos]
map = "ds/world.tif"
images = "photos"
truth = "photos/truth.csv"
radius_m = 2
)");
  const auto r = testing::run_shell(kSkyfix + " bench " + (dir / "bench.toml").string() + " --no-plots");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto cells = read_rows(dir / "out" / "results.csv");
  ASSERT_EQ(cells.size(), 2u) << "sift and orb with bf; no naive cell for photos";
  for (const char* f : {"sift", "orb"}) {
    const auto* c = find_cell(cells, f, "bf", "ransac");
    ASSERT_TRUE(c) << f;
    EXPECT_EQ(c->at("frames"), "5");
    EXPECT_EQ(c->at("localized"), "5") << f;
    EXPECT_EQ(c->at("false_fixes"), "0") << f;
    const CsvTable fixes = CsvTable::read(dir / "out" / "fixes" / (std::string("photos_") + f + "_bf_ransac.csv"));
    EXPECT_EQ(fixes.rows(), 5u);
  }
  EXPECT_NE(slurp(dir / "out" / "results.md").find("Photos: data set 'photos'"), std::string::npos);
  EXPECT_EQ(r.output.find("[info]"), std::string::npos) << "the pipelines' own log lines are kept out of the bench's";
  // A photo without a truth row is an error naming it.
  dir.write("photos/extra.png", testing::read_file(dir / "photos" / "0000.png"));
  const auto e = testing::run_shell(kSkyfix + " bench " + (dir / "bench.toml").string() + " --no-plots -q " +
                                    "--set 'matrix.features=[\"orb\"]' -o " + (dir / "o2").string());
  EXPECT_EQ(e.code, 1) << e.output;
  EXPECT_NE(e.output.find("photo extra.png has no row in"), std::string::npos) << e.output;
}

// Matchers and filters may be node types too, in tile_matcher's place; they are checked at
// validation like the feature stages.
TEST(Bench, MatcherAndFilterStagesTakeTileMatchersPlace) {
  TempDir dir("bench_match_stages");
  write_small_bench(dir);
  const fs::path d = dir.path();
  const auto r = testing::run_shell(kSkyfix + " bench " + (d / "bench.toml").string() +
                                    " -q --no-plots --set rotation.enabled=false --set 'matrix.features=[\"orb\"]'"
                                    " --set 'matrix.matchers=[\"matcher ratio=0.8\"]'"
                                    " --set 'matrix.filters=[\"ransac method=usac_magsac\"]'");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto cells = read_rows(d / "out" / "results.csv");
  ASSERT_EQ(cells.size(), 1u);
  const auto* c = find_cell(cells, "orb", "matcher ratio=0.8", "ransac method=usac_magsac");
  ASSERT_TRUE(c);
  EXPECT_GE(std::stoi(c->at("localized")), 5);
  EXPECT_EQ(c->at("false_fixes"), "0");
  const auto bad = testing::run_shell(kSkyfix + " bench " + (d / "bench.toml").string() +
                                      " --set 'matrix.matchers=[\"sift\"]' --set 'matrix.filters=[\"matcher\"]'");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("[matrix] matchers: node type 'sift' does not fit: it takes image (Image) and emits "
                            "features (Features); a matcher stage takes two Features"),
            std::string::npos)
      << bad.output;
  EXPECT_NE(bad.output.find("[matrix] filters: node type 'matcher' does not fit"), std::string::npos) << bad.output;
}

// Ctrl-C: the running cell finishes, what finished is written, exit 130.
TEST(Bench, CtrlCWritesTheFinishedCellsAndExits130) {
  TempDir dir("bench_sigint");
  write_small_bench(dir);
  const fs::path d = dir.path();
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::freopen((d / "stderr.txt").c_str(), "w", stderr);
    execl(kSkyfix.c_str(), "skyfix", "bench", (d / "bench.toml").c_str(), "-j", "1", "--no-plots", "--set",
          "rotation.enabled=false", static_cast<char*>(nullptr));
    _exit(127);
  }
  bool started = false;
  for (int i = 0; i < 6000 && !started; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    started = slurp(d / "stderr.txt").find("[1/4]") != std::string::npos;
  }
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(started) << slurp(d / "stderr.txt");
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130) << slurp(d / "stderr.txt");
  EXPECT_FALSE(fs::exists(d / "out" / "results.csv"));
  const auto partial = read_rows(d / "out" / "results.partial.csv");
  EXPECT_GE(partial.size(), 1u);
  EXPECT_LT(partial.size(), 4u);
  EXPECT_NE(slurp(d / "stderr.txt").find("results.partial.csv"), std::string::npos);
}

TEST(Bench, DocIsGeneratedFromTheSchemaAndListsEverySection) {
  const auto r = testing::run_shell(kSkyfix + " describe bench --markdown");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* s : {"[bench]", "[matrix]", "[queries]", "[map]", "[tile_matcher]", "[rotation]", "[dataset]"})
    EXPECT_NE(r.output.find(s), std::string::npos) << s;
  const std::string doc = testing::read_file(std::string(SKYFIX_SOURCE_DIR) + "/docs/bench.md");
  const std::string marker = "<!-- generated: skyfix describe bench --markdown -->\n";
  const auto at = doc.find(marker);
  ASSERT_NE(at, std::string::npos) << "docs/bench.md lost its generated section marker";
  EXPECT_EQ(doc.substr(at + marker.size()), r.output) << "docs/bench.md is stale: run `make docs`";
}

}  // namespace
}  // namespace skyfix
