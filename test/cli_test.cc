// The skyfix command line as users call it: exit codes, error format, docs, Ctrl-C.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <thread>

#include "skyfix/sensors/io/csv.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

using testing::TempDir;

using Result = testing::ShellResult;
Result sh(const std::string& cmd) { return testing::run_shell(cmd); }

const std::string kSkyfix = std::string(SKYFIX_BIN_DIR) + "/skyfix";

int count_lines_with(const std::string& text, const std::string& needle) {
  int n = 0;
  for (std::size_t p = 0; (p = text.find(needle, p)) != std::string::npos; p += needle.size()) ++n;
  return n;
}

}  // namespace

TEST(Cli, ValidateReportsEightKindsOfErrorsWithLocationsAndExits2) {
  TempDir dir("cli_validate");
  dir.write("bad.toml", R"([[node]]
name = "imu"
type = "signal_sourc"

[[node]]
name = "cam"
type = "signal_source"
rate_hzz = 10

[[node]]
name = "cam2"
type = "signal_source"
duration_s = "long"

[[node]]
name = "cam3"
type = "signal_source"
rate_hz = -5

[[node]]
name = "typed"
type = "image_sink"
inputs = { image = "cam3.out" }

[[node]]
name = "pick"
type = "resample"
inputs = { signal = "cam3.out" }

[[node]]
name = "a"
type = "passthrough"
inputs = { in = "b.out" }

[[node]]
name = "b"
type = "passthrough"
inputs = { in = "a.out" }

[[node]]
name = "cam"
type = "null_sink"
inputs = { in = "cam2.out" }
)");
  const Result r = sh(kSkyfix + " validate " + (dir / "bad.toml").string());
  EXPECT_EQ(r.code, 2) << r.output;
  const std::string f = (dir / "bad.toml").string();
  EXPECT_EQ(count_lines_with(r.output, ": error: "), 8) << r.output;
  EXPECT_NE(r.output.find(f + ":3:8: error: node 'imu': unknown node type 'signal_sourc'; did you mean 'signal_source'?"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find(f + ":8:12: error: unknown parameter 'rate_hzz'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("did you mean 'rate_hz'?"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(f + ":13:14: error: parameter 'duration_s' of node 'cam2' (signal_source): expects double"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find(f + ":18:11: error: parameter 'rate_hz' of node 'cam3' (signal_source): value -5 is out of range"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find(f + ":23:20: error: port type mismatch: input 'image' of node 'typed' (image_sink) expects "
                              "Image, but output 'out' of node 'cam3' (signal_source) produces Scalar"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find(f + ":26:8: error: required input 'trigger' of node 'pick' (resample) is not connected"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("error: cycle: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(f + ":41:8: error: duplicate node name 'cam' (first declared at " + f + ":6:8)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("8 errors"), std::string::npos) << r.output;
}

TEST(Cli, TomlSyntaxErrorHasLineAndColumn) {
  TempDir dir("cli_syntax");
  dir.write("s.toml", "[[node]]\nname = \"x\"\ntype = \"a\" \"b\"\n");
  const Result r = sh(kSkyfix + " validate " + (dir / "s.toml").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find((dir / "s.toml").string() + ":3:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("error: TOML syntax"), std::string::npos) << r.output;
}

TEST(Cli, ValidRunWritesOutputAndValidateSaysOk) {
  TempDir dir("cli_run");
  dir.write("p.toml", R"([[node]]
name = "src"
type = "signal_source"
rate_hz = 10
duration_s = 1
[[node]]
name = "out"
type = "csv_sink"
path = "out.csv"
inputs = { in = "src" }
)");
  EXPECT_EQ(sh(kSkyfix + " validate " + (dir / "p.toml").string()).code, 0);
  const Result r = sh(kSkyfix + " run " + (dir / "p.toml").string() + " --stats --set src.duration_s=2");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("p50_us"), std::string::npos) << r.output;
  EXPECT_EQ(CsvTable::read(dir / "out.csv").rows(), 20u) << "--set overrode the duration";
  const Result g = sh(kSkyfix + " graph " + (dir / "p.toml").string());
  EXPECT_NE(g.output.find("\"src\" -> \"out\""), std::string::npos) << g.output;
}

TEST(Cli, UsageErrorsExit2) {
  EXPECT_EQ(sh(kSkyfix + " run").code, 2);
  EXPECT_EQ(sh(kSkyfix + " frobnicate").code, 2);
  EXPECT_EQ(sh(kSkyfix + " describe no_such_type").code, 2);
  EXPECT_EQ(sh(kSkyfix + " --help").code, 0);
}

TEST(Cli, DescribeShowsPortsAndParameters) {
  const Result r = sh(kSkyfix + " describe image_folder");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.output.find("Outputs:"), std::string::npos);
  EXPECT_NE(r.output.find("rate_hz"), std::string::npos);
  EXPECT_NE(r.output.find("default 10.0 Hz, [0.001, 10000]"), std::string::npos) << r.output;
}

TEST(Cli, PluginsDocIsGeneratedFromTheContracts) {
  const Result r = sh("env -u SKYFIX_PLUGIN_PATH " + kSkyfix + " describe --all --markdown");
  ASSERT_EQ(r.code, 0);
  EXPECT_EQ(testing::read_file(std::string(SKYFIX_SOURCE_DIR) + "/docs/plugins.md"), r.output)
      << "docs/plugins.md is stale: run `make docs`";
}

TEST(Cli, CtrlCStopsCleanlyWithExit130) {
  TempDir dir("cli_sigint");
  dir.write("long.toml", R"([executor]
type = "realtime"
[[node]]
name = "src"
type = "signal_source"
rate_hz = 200
duration_s = 3600
[[node]]
name = "out"
type = "csv_sink"
path = "out.csv"
flush_every = 1
inputs = { in = "src" }
)");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::freopen("/dev/null", "w", stderr);
    execl(kSkyfix.c_str(), "skyfix", "run", (dir / "long.toml").c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Interrupt once the run is under way (rows on disk), however slow this build starts.
  std::size_t rows_before = 0;
  for (int i = 0; i < 3000 && rows_before < 20; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const std::string text = testing::read_file(dir / "out.csv");
    rows_before = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
  }
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const CsvTable t = CsvTable::read(dir / "out.csv");
  ASSERT_GE(rows_before, 20u);
  EXPECT_GE(t.rows() + 1, rows_before) << "rows written before the stop are kept, and the file ends cleanly";
}

TEST(Cli, SimulateWritesADatasetAndReportsConfigErrors) {
  TempDir dir("cli_sim");
  dir.write("sim.toml", R"([world]
size_px = 512
gsd_m = 1.0
[flight]
plan = "hover"
hover_s = 3
[camera]
rate_hz = 2
[output]
path = "ds"
)");
  const Result ok = sh(kSkyfix + " simulate " + (dir / "sim.toml").string());
  EXPECT_EQ(ok.code, 0) << ok.output;
  EXPECT_NE(ok.output.find("simulate: frames: 100%"), std::string::npos) << ok.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "ds" / "manifest.toml"));
  const Result quiet = sh(kSkyfix + " simulate -q " + (dir / "sim.toml").string() + " --set camera.rate_hz=1");
  EXPECT_EQ(quiet.code, 0);
  EXPECT_EQ(quiet.output, "") << "--quiet prints nothing";
  dir.write("bad.toml", "[flight]\nplan = \"circle\"\n");
  const Result bad = sh(kSkyfix + " simulate " + (dir / "bad.toml").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("bad.toml:2:8: error: parameter 'plan' of [flight]"), std::string::npos) << bad.output;
}

TEST(Cli, SimulateDocIsGeneratedFromTheSchema) {
  const Result r = sh(kSkyfix + " describe simulate --markdown");
  ASSERT_EQ(r.code, 0);
  const std::string doc = testing::read_file(std::string(SKYFIX_SOURCE_DIR) + "/docs/simulate.md");
  const std::string marker = "<!-- generated: skyfix describe simulate --markdown -->\n";
  const auto at = doc.find(marker);
  ASSERT_NE(at, std::string::npos) << "docs/simulate.md lost its generated section marker";
  EXPECT_EQ(doc.substr(at + marker.size()), r.output) << "docs/simulate.md is stale: run `make docs`";
}

TEST(Cli, DeployBinaryRunsWithStaticPluginsOnly) {
  TempDir dir("cli_deploy");
  dir.write("p.toml", R"([[node]]
name = "src"
type = "signal_source"
duration_s = 0.5
[[node]]
name = "out"
type = "csv_sink"
path = "out.csv"
inputs = { in = "src" }
)");
  const std::string deploy = std::string(SKYFIX_BIN_DIR) + "/skyfix-deploy";
  const Result p = sh(deploy + " plugins");
  EXPECT_NE(p.output.find("csv_sink"), std::string::npos);
  EXPECT_EQ(p.output.find("probe"), std::string::npos) << "nothing is loaded from SKYFIX_PLUGIN_PATH";
  EXPECT_EQ(sh(deploy + " run " + (dir / "p.toml").string()).code, 0);
  EXPECT_EQ(CsvTable::read(dir / "out.csv").rows(), 50u);
}

// A pinned config: the right SHA-256 runs, a wrong one (or a changed file) exits 2 naming the file.
TEST(Cli, DeployRefusesAConfigWhoseHashIsNotTheExpectedOne) {
  TempDir dir("cli_pin");
  dir.write("p.toml", "[[node]]\nname = \"src\"\ntype = \"signal_source\"\nduration_s = 0.1\n[[node]]\nname = \"out\"\n"
                      "type = \"csv_sink\"\npath = \"out.csv\"\ninputs = { in = \"src\" }\n");
  const std::string deploy = std::string(SKYFIX_BIN_DIR) + "/skyfix-deploy", file = (dir / "p.toml").string();
  const Result hash = sh("sha256sum " + file + " | cut -c1-64");
  ASSERT_EQ(hash.code, 0);
  const std::string good = hash.output.substr(0, 64);
  EXPECT_EQ(sh(deploy + " run " + file + " --expect-sha256 " + good).code, 0);
  EXPECT_EQ(CsvTable::read(dir / "out.csv").rows(), 10u);
  std::string bad = good;
  bad[0] = bad[0] == '0' ? '1' : '0';
  const Result r = sh(deploy + " run " + file + " --expect-sha256 " + bad);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find(file), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not the expected " + bad), std::string::npos) << r.output;
  dir.write("p.toml", testing::read_file(file) + "# changed\n");
  EXPECT_EQ(sh(deploy + " run " + file + " --expect-sha256 " + good).code, 2) << "a changed file is refused";
  EXPECT_EQ(sh(deploy + " validate " + file + " --expect-sha256 " + good).code, 2);
}

// A config built into the binary (skyfix_add_deploy_binary CONFIG, as -DSKYFIX_DEPLOY_CONFIG):
// `run` with no file runs it, `validate` names it, and its pin is the file's SHA-256.
TEST(Cli, DeployBinaryRunsItsEmbeddedConfig) {
  const std::string bin = std::string(SKYFIX_BIN_DIR) + "/skyfix-deploy-embedded";
  const std::filesystem::path cfg = std::filesystem::path(SKYFIX_BIN_DIR) / "../test/embedded/pipeline.toml";
  const std::filesystem::path out = cfg.parent_path() / "embedded_out.csv";
  std::filesystem::remove(out);
  const Result v = sh(bin + " validate");
  EXPECT_EQ(v.code, 0) << v.output;
  EXPECT_NE(v.output.find("embedded:"), std::string::npos) << v.output;
  const Result r = sh(bin + " run");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(CsvTable::read(out).rows(), 50u) << "its relative path resolves against the config's folder at build time";
  const std::string sha = sh("sha256sum " + cfg.string() + " | cut -c1-64").output.substr(0, 64);
  EXPECT_EQ(sh(bin + " run --expect-sha256 " + sha).code, 0);
  const Result bad = sh(bin + " run --expect-sha256 " + std::string(64, 'a'));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("embedded:"), std::string::npos) << bad.output;
}

}  // namespace skyfix

namespace skyfix {

// The visual GPS user path: a world, test frames with truth, a tile database, `locate`.
TEST(Cli, DbBuildAndLocateFindEveryFrameOfASmallWorld) {
  TempDir dir("cli_vgps");
  dir.write("sim.toml", "[world]\nsize_px = 1024\n[flight]\nplan = \"hover\"\nhover_s = 1\n[camera]\nrate_hz = 1\n"
                        "[output]\npath = \"ds\"\n");
  ASSERT_EQ(sh(kSkyfix + " simulate -q " + (dir / "sim.toml").string()).code, 0);
  const std::string world = (dir / "ds" / "world.tif").string(), db = (dir / "m.db").string();
  const Result q = sh(kSkyfix + " queries --map " + world + " --out " + (dir / "q").string() +
                      " --count 8 --size 320 --scale-min 0.9 --scale-max 1.1");
  ASSERT_EQ(q.code, 0) << q.output;
  const Result b = sh(kSkyfix + " db build --map " + world + " --tile 256 --n-features 800 --out " + db);
  ASSERT_EQ(b.code, 0) << b.output;
  EXPECT_NE(b.output.find("db build: tiles: 100% (49/49)"), std::string::npos) << b.output;
  // The same command again finds every tile done.
  const Result again = sh(kSkyfix + " db build --map " + world + " --tile 256 --n-features 800 --out " + db);
  EXPECT_NE(again.output.find("49 resumed"), std::string::npos) << again.output;
  const Result other = sh(kSkyfix + " db build --map " + world + " --tile 512 --out " + db);
  EXPECT_EQ(other.code, 1);
  EXPECT_NE(other.output.find("tile_px (file: 256, now: 512)"), std::string::npos) << other.output;
  const Result info = sh(kSkyfix + " db info " + db);
  EXPECT_NE(info.output.find("tiles: 49"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("global_index: bow branching=16"), std::string::npos) << info.output;
  // The global index retrained in place, with other settings.
  const Result index = sh(kSkyfix + " db index -q --index-features 300 " + db);
  ASSERT_EQ(index.code, 0) << index.output;
  EXPECT_NE(sh(kSkyfix + " db info " + db).output.find("index_features=300"), std::string::npos);
  // A cache that cannot hold the largest tile: refused by validate, naming what would do.
  const std::string big = (dir / "big.db").string();
  ASSERT_EQ(sh(kSkyfix + " db build -q --map " + world + " --tile 1024 --n-features 6000 --out " + big).code, 0);
  const Result small_cache = sh(kSkyfix + " validate " + std::string(SKYFIX_SOURCE_DIR) + "/configs/vgps.toml --set map.path=" +
                                big + " --set map.cache_mb=1");
  EXPECT_EQ(small_cache.code, 2);
  EXPECT_NE(small_cache.output.find("'cache_mb' of node 'map' (tile_matcher): 1 MB holds less than the map's largest tile"),
            std::string::npos) << small_cache.output;

  const Result loc = sh(kSkyfix + " locate --map " + db + " --images " + (dir / "q").string() + " --out " +
                        (dir / "fixes.csv").string() + " --draw " + (dir / "pics").string());
  ASSERT_EQ(loc.code, 0) << loc.output;
  EXPECT_NE(loc.output.find("locate: wrote"), std::string::npos) << loc.output;
  const CsvTable fixes = CsvTable::read(dir / "fixes.csv");
  const CsvTable truth = CsvTable::read(dir / "q" / "truth.csv");
  for (const char* col : {"image", "timestamp_ns", "status", "lat", "lon", "alt_m", "heading_deg", "inliers"})
    EXPECT_GE(fixes.column(col), 0) << col;
  ASSERT_EQ(fixes.rows(), 8u);
  for (std::size_t r = 0; r < fixes.rows(); ++r) {
    EXPECT_EQ(fixes.cell(r, fixes.column("status")), "ok") << fixes.cell(r, fixes.column("reason"));
    EXPECT_EQ(fixes.cell(r, fixes.column("image")), truth.cell(r, truth.column("image")));
    const double de = std::stod(fixes.cell(r, fixes.column("east_m"))) - std::stod(truth.cell(r, truth.column("easting_m")));
    const double dn = std::stod(fixes.cell(r, fixes.column("north_m"))) - std::stod(truth.cell(r, truth.column("northing_m")));
    EXPECT_LT(std::hypot(de, dn), 1.0);
    const double dh = std::stod(fixes.cell(r, fixes.column("heading_deg"))) - std::stod(truth.cell(r, truth.column("heading_deg")));
    EXPECT_LT(std::abs(std::remainder(dh, 360.0)), 1.0);
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "pics" / "0000_match.jpg"));
  const Result missing = sh(kSkyfix + " locate --map " + (dir / "none.db").string() + " --images " +
                            (dir / "q").string() + " --out " + (dir / "f2.csv").string());
  EXPECT_NE(missing.code, 0);
  EXPECT_NE(missing.output.find("none.db' does not exist"), std::string::npos) << missing.output;

  // A map of another descriptor: refused before the first frame, with what to do.
  const std::string root = (dir / "root.db").string();
  const Result rb = sh(kSkyfix + " db build -q --map " + world + " --tile 512 --features sift --set rootsift=true --out " + root);
  ASSERT_EQ(rb.code, 0) << rb.output;
  const Result rinfo = sh(kSkyfix + " db info " + root);
  EXPECT_NE(rinfo.output.find("descriptor_params: rootsift=true"), std::string::npos) << rinfo.output;
  EXPECT_NE(rinfo.output.find("feature_params: black_level=8 contrast_threshold=0.04"), std::string::npos) << rinfo.output;
  const Result refused = sh(kSkyfix + " locate --map " + root + " --images " + (dir / "q").string() + " --out " +
                            (dir / "f3.csv").string());
  EXPECT_EQ(refused.code, 1) << refused.output;
  EXPECT_NE(refused.output.find("the map holds sift (rootsift=true) features but the frames' are sift "
                                "(rootsift=false): other descriptor parameters"),
            std::string::npos)
      << refused.output;
  // ... and accepted when the frames' node is given the map's descriptor.
  const Result same = sh(kSkyfix + " locate --map " + root + " --images " + (dir / "q").string() + " --out " +
                         (dir / "f4.csv").string() + " --set features.rootsift=true");
  EXPECT_EQ(same.code, 0) << same.output;
  // --features takes node types that emit Features, nothing else.
  const Result not_features = sh(kSkyfix + " db build --map " + world + " --features matcher --out " + (dir / "x.db").string());
  EXPECT_EQ(not_features.code, 2) << not_features.output;
  EXPECT_NE(not_features.output.find("node type 'matcher' does not fit a feature stage"), std::string::npos)
      << not_features.output;
  const Result typo = sh(kSkyfix + " db build --map " + world + " --features sfit --out " + (dir / "x.db").string());
  EXPECT_EQ(typo.code, 2) << typo.output;
  EXPECT_NE(typo.output.find("did you mean 'sift'"), std::string::npos) << typo.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.db"));
}


TEST(Cli, HelmertFitsTwoPointFilesAndNamesBadInput) {
  TempDir dir("cli_helmert");
  // Targets = the points moved 10 m east and scaled by 1.001 about the origin.
  std::string a = "name,x,y,z\n", b = "name,x,y,z\n";
  const double pts[6][3] = {{0, 0, 0}, {100, 0, 5}, {0, 100, 2}, {100, 100, 8}, {50, 20, 30}, {20, 70, 1}};
  for (int i = 0; i < 6; ++i) {
    a += "p" + std::to_string(i) + "," + std::to_string(pts[i][0]) + "," + std::to_string(pts[i][1]) + "," +
         std::to_string(pts[i][2]) + "\n";
    b += "p" + std::to_string(i) + "," + std::to_string(pts[i][0] * 1.001 + 10) + "," +
         std::to_string(pts[i][1] * 1.001) + "," + std::to_string(pts[i][2] * 1.001) + "\n";
  }
  dir.write("a.csv", a);
  dir.write("b.csv", b);
  const Result ok = sh(kSkyfix + " helmert --from " + (dir / "a.csv").string() + " --to " + (dir / "b.csv").string() +
                       " --json " + (dir / "h.json").string());
  ASSERT_EQ(ok.code, 0) << ok.output;
  EXPECT_NE(ok.output.find("scale                        1000.0 ppm"), std::string::npos) << ok.output;
  EXPECT_EQ(ok.output.find("-0.0"), std::string::npos) << "no negative zeros: " << ok.output;
  EXPECT_NE(testing::read_file(dir / "h.json").find("\"scale\": 1.001"), std::string::npos);
  dir.write("c.csv", "name,x,y\np0,0,0\n");
  const Result few = sh(kSkyfix + " helmert --from " + (dir / "a.csv").string() + " --to " + (dir / "c.csv").string());
  EXPECT_EQ(few.code, 1);
  EXPECT_NE(few.output.find("1 point pairs; 7 parameters need at least 3"), std::string::npos) << few.output;
  EXPECT_NE(few.output.find("5 points without a partner"), std::string::npos) << few.output;
  dir.write("d.csv", "label,foo\nx,1\n");
  const Result cols = sh(kSkyfix + " helmert --from " + (dir / "d.csv").string() + " --to " + (dir / "b.csv").string());
  EXPECT_EQ(cols.code, 1);
  EXPECT_NE(cols.output.find("d.csv: no coordinates"), std::string::npos) << cols.output;
}

TEST(Cli, GeorefReportsConfigErrorsWithLocations) {
  TempDir dir("cli_georef");
  dir.write("bad.toml", "[photos]\npath = \"nowhere\"\n[selection]\nmax_blurr = 0.3\n[camera]\nattitude = \"sideways\"\n");
  const Result bad = sh(kSkyfix + " georef " + (dir / "bad.toml").string());
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("bad.toml:4:13: error: unknown parameter 'max_blurr' for [selection]; did you mean 'max_blur'?"),
            std::string::npos)
      << bad.output;
  EXPECT_NE(bad.output.find("bad.toml:6:12: error: parameter 'attitude' of [camera]"), std::string::npos) << bad.output;
  dir.write("empty.toml", "[photos]\npath = \"nowhere\"\n");
  const Result missing = sh(kSkyfix + " georef " + (dir / "empty.toml").string());
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.output.find("nowhere"), std::string::npos) << missing.output;
}

// The generated section of `doc` (after its marker) is what `skyfix describe TOOL --markdown` prints.
void expect_generated_doc(const std::string& tool, const std::string& doc_name) {
  const Result r = sh(kSkyfix + " describe " + tool + " --markdown");
  ASSERT_EQ(r.code, 0);
  const std::string doc = testing::read_file(std::string(SKYFIX_SOURCE_DIR) + "/docs/" + doc_name);
  const std::string marker = "<!-- generated: skyfix describe " + tool + " --markdown -->\n";
  const auto at = doc.find(marker);
  ASSERT_NE(at, std::string::npos) << "docs/" << doc_name << " lost its generated section marker";
  // The section runs to the heading of the next generated section, or to the end.
  const auto start = at + marker.size();
  const auto later = doc.find("<!-- generated: ", start);
  const auto end = later == std::string::npos ? std::string::npos : doc.rfind("\n## ", later) + 1;
  EXPECT_EQ(doc.substr(start, end == std::string::npos ? std::string::npos : end - start), r.output)
      << "docs/" << doc_name << " is stale: run `make docs`";
}

TEST(Cli, GeorefDocIsGeneratedFromTheSchema) { expect_generated_doc("georef", "georef.md"); }

TEST(Cli, DbPrepareDocIsGeneratedFromTheSchema) { expect_generated_doc("db-prepare", "swarm.md"); }

TEST(Cli, SwarmDocIsGeneratedFromTheSchema) { expect_generated_doc("swarm", "swarm.md"); }

TEST(Cli, DbPrepareReportsConfigErrorsWithTheirLocationAndNeedsPhotos) {
  testing::TempDir dir("cli_db_prepare");
  dir.write("bad.toml", "[photos]\npath = \"p\"\n[views]\nview_pix = 512\ngeoreference = \"affine\"\n");
  const Result bad = sh(kSkyfix + " db prepare " + (dir / "bad.toml").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("bad.toml:4:12: error: unknown parameter 'view_pix' for [views]; did you mean 'view_px'?"),
            std::string::npos)
      << bad.output;
  EXPECT_NE(bad.output.find("bad.toml:5:16: error: parameter 'georeference' of [views]"), std::string::npos)
      << bad.output;
  const Result none = sh(kSkyfix + " db prepare");
  EXPECT_EQ(none.code, 2);
  EXPECT_NE(none.output.find("give --images DIR"), std::string::npos) << none.output;
  std::filesystem::create_directories(dir / "empty");
  const Result empty = sh(kSkyfix + " db prepare --images " + (dir / "empty").string() + " --out " +
                          (dir / "ref.db").string());
  EXPECT_EQ(empty.code, 1);
  EXPECT_NE(empty.output.find("no photos in"), std::string::npos) << empty.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "ref.db")) << "nothing written";
}

}  // namespace skyfix
