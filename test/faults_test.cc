// Faults and bad input (docs/reliability.md, the fault matrix): each fault injected by
// test/kit/faults.h into a copy of simulated or real data, and what the run does with it.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "skyfix/core/config/config.h"
#include "skyfix/core/graph/executor.h"
#include "skyfix/core/msg/basic.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/image_folder.h"
#include "skyfix/sensors/io/ulog.h"
#include "skyfix/test/kit/data.h"
#include "skyfix/test/kit/faults.h"
#include "skyfix/test/kit/node_runner.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

namespace fs = std::filesystem;
using testing::NodeRunner;
using testing::TempDir;
namespace faults = testing::faults;

const std::string kSkyfix = std::string(SKYFIX_BIN_DIR) + "/skyfix";

std::uint64_t count(const std::map<std::string, std::uint64_t>& m, const std::string& key) {
  auto it = m.find(key);
  return it == m.end() ? 0 : it->second;
}

// Textured frames (so that JPEG has entropy-coded data worth cutting), as PNG.
void write_textured_frames(const fs::path& dir, int n) {
  fs::create_directories(dir);
  cv::RNG rng(7);
  for (int i = 0; i < n; ++i) {
    cv::Mat m(96, 128, CV_8UC3);
    rng.fill(m, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(m, m, cv::Size(5, 5), 1.5);
    cv::imwrite((dir / ("f" + std::to_string(i) + ".png")).string(), m);
  }
}

// Re-encodes dir/f<i>.png as dir/f<i>.jpg.
fs::path to_jpeg(const fs::path& dir, int i) {
  const fs::path png = dir / ("f" + std::to_string(i) + ".png"), jpg = dir / ("f" + std::to_string(i) + ".jpg");
  cv::imwrite(jpg.string(), cv::imread(png.string()));
  fs::remove(png);
  return jpg;
}

RunStats run_text(const std::string& toml, const TempDir& dir, const RunOptions& opt = {}) {
  return testing::run_graph_text(toml, dir.path(), opt);
}
const NodeRunStats& node(const RunStats& s, const std::string& name) { return testing::node_stats(s, name); }

}  // namespace

// A truncated JPEG decodes (the missing rows gray), so the decoder alone would pass it on.
TEST(Faults, ATruncatedJpegDecodesSoItsEndIsChecked) {
  TempDir dir("trunc_jpeg");
  write_textured_frames(dir / "f", 1);
  const fs::path jpg = to_jpeg(dir / "f", 0);
  faults::truncate(jpg, 0.7);
  EXPECT_FALSE(cv::imread(jpg.string()).empty()) << "OpenCV decodes the first 70 % and fills the rest";
  EXPECT_EQ(read_image_file(jpg, cv::IMREAD_COLOR).problem, "truncated image");
  // A JPEG with an EXIF thumbnail (its own SOS and EOI early in the file) and the main image cut.
  const std::vector<unsigned char> whole = faults::read_bytes(jpg);
  EXPECT_EQ(image_truncation({0xFF, 0xD8, 0xFF, 0xE1, 0xFF, 0xDA, 1, 2, 0xFF, 0xD9, 0xFF, 0xDA, 3, 4}),
            "truncated image");
  EXPECT_EQ(image_truncation({0xFF, 0xD8, 0xFF, 0xE1, 0xFF, 0xDA, 1, 2, 0xFF, 0xD9, 0xFF, 0xDA, 3, 0xFF, 0xD9}), "");
}

TEST(Faults, ImageFolderSkipsCorruptEmptyAndTruncatedFramesCountingEachReason) {
  TempDir dir("img_faults");
  const fs::path f = dir / "frames";
  write_textured_frames(f, 12);
  for (int i : {2, 5, 9}) faults::corrupt_header(to_jpeg(f, i));
  faults::make_empty(f / "f7.png");
  faults::truncate(f / "f10.png", 0.5);
  faults::truncate(to_jpeg(f, 11), 0.6);  // decodes, but is cut
  NodeRunner r("type = \"image_folder\"\npath = \"frames\"", dir.path().string());
  r.run();
  std::vector<std::string> sources;
  for (const auto& p : r.outputs("image")) sources.push_back(p.get<msg::Image>().source);
  EXPECT_EQ(sources, (std::vector<std::string>{"f0.png", "f1.png", "f3.png", "f4.png", "f6.png", "f8.png"}));
  const auto& s = r.node_stats();
  EXPECT_EQ(count(s.skipped, "undecodable image"), 3u);
  EXPECT_EQ(count(s.skipped, "empty file"), 1u);
  EXPECT_EQ(count(s.skipped, "truncated image"), 2u);
  ASSERT_EQ(s.skipped_examples.at("undecodable image").size(), 3u);
  EXPECT_EQ(fs::path(s.skipped_examples.at("undecodable image")[0]).filename(), "f2.jpg");
  EXPECT_NE(r.stats().table().find("undecodable image: " + (f / "f2.jpg").string()), std::string::npos)
      << r.stats().table();

  // on_bad_input = "fail": the first bad file ends the run, named.
  NodeRunner strict("type = \"image_folder\"\npath = \"frames\"\non_bad_input = \"fail\"", dir.path().string());
  try {
    strict.run();
    FAIL() << "the run went on";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("undecodable image: " + (f / "f2.jpg").string()), std::string::npos)
        << e.what();
  }
}

// The acceptance run: `skyfix locate` over a folder with 3 corrupt JPEGs, 1 empty file and 1
// truncated PNG among 10 frames of a simulated world.
TEST(Faults, LocateOverAFolderWithFiveBadFramesFixesTheOthersAndNamesTheFive) {
  TempDir dir("locate_faults");
  dir.write("sim.toml",
            "[world]\nsize_px = 1024\n[flight]\nplan = \"hover\"\nhover_s = 1\n[camera]\nrate_hz = 1\n"
            "[output]\npath = \"ds\"\n");
  std::string log;
  ASSERT_EQ(testing::sh(kSkyfix + " simulate -q " + (dir / "sim.toml").string(), log), 0) << log;
  const std::string world = (dir / "ds" / "world.tif").string(), db = (dir / "m.db").string();
  ASSERT_EQ(testing::sh(kSkyfix + " queries --map " + world + " --out " + (dir / "q").string() +
                            " --count 10 --size 320 --scale-min 0.9 --scale-max 1.1",
                        log),
            0)
      << log;
  ASSERT_EQ(testing::sh(kSkyfix + " db build -q --map " + world + " --tile 256 --n-features 800 --out " + db, log), 0)
      << log;
  const fs::path q = dir / "q";
  std::vector<std::string> bad;
  for (const char* n : {"0001", "0004", "0006"}) {  // 3 corrupt JPEGs
    const fs::path jpg = q / (std::string(n) + ".jpg");
    cv::imwrite(jpg.string(), cv::imread((q / (std::string(n) + ".png")).string()));
    fs::remove(q / (std::string(n) + ".png"));
    faults::corrupt_header(jpg);
    bad.push_back(jpg.string());
  }
  faults::make_empty(q / "0002.png");
  faults::truncate(q / "0008.png", 0.5);
  bad.push_back((q / "0002.png").string());
  bad.push_back((q / "0008.png").string());

  const testing::ShellResult run = testing::run_shell(kSkyfix + " locate --map " + db + " --images " + q.string() +
                                                      " --out " + (dir / "fixes.csv").string());
  ASSERT_EQ(run.code, 0) << run.output;
  const CsvTable fixes = CsvTable::read(dir / "fixes.csv");
  ASSERT_EQ(fixes.rows(), 5u) << run.output;
  std::vector<std::string> images;
  for (std::size_t r = 0; r < fixes.rows(); ++r) {
    images.push_back(fixes.cell(r, fixes.column("image")));
    EXPECT_EQ(fixes.cell(r, fixes.column("status")), "ok");
  }
  EXPECT_EQ(images, (std::vector<std::string>{"0000.png", "0003.png", "0005.png", "0007.png", "0009.png"}));
  for (const auto& b : bad) EXPECT_NE(run.output.find(b), std::string::npos) << b << " is named\n" << run.output;
  EXPECT_NE(run.output.find("skipped 5 records it could not use: 1 empty file, 1 truncated image, 3 undecodable image"),
            std::string::npos)
      << run.output;

  const testing::ShellResult strict =
      testing::run_shell(kSkyfix + " locate --map " + db + " --images " + q.string() + " --out " +
                         (dir / "strict.csv").string() + " --set camera.on_bad_input=fail");
  EXPECT_EQ(strict.code, 1) << strict.output;
  EXPECT_NE(strict.output.find("undecodable image: " + bad[0]), std::string::npos) << strict.output;
}

TEST(Faults, CsvLogSkipsRowsThatDoNotParseNanBackwardsRepeatedAndACutLastRow) {
  TempDir dir("csv_faults");
  std::string text = "timestamp_ns,gx,gy,gz,ax,ay,az,baro\n";
  for (int i = 0; i < 20; ++i)
    text += std::to_string(i * 10) + ",0.1,0.2,0.3,0,0,-9.8," + (i % 2 ? "" : std::to_string(100 + i)) + "\n";
  dir.write("log.csv", text);
  const fs::path log = dir / "log.csv";
  faults::set_csv_cell(log, 3, "gx", "nan");          // imu at 30 ns: NaN
  faults::set_csv_cell(log, 4, "baro", "inf");        // baro at 40 ns: Inf (its imu is fine)
  faults::set_csv_cell(log, 5, "gy", "0.2x");         // imu at 50 ns: not a number
  faults::swap_csv_rows(log, 8, 9);                   // 90 then 80: 80 goes backwards
  faults::duplicate_csv_row(log, 12);                 // 120 twice: the second imu repeats
  faults::set_csv_cell(log, 15, "timestamp_ns", "");  // 140 (row 15 since the duplicate): no time
  faults::cut_last_csv_row(log);                      // 190 cut mid-record
  NodeRunner r(
      "type = \"csv_log\"\npath = \"log.csv\"\nimu = [\"gx\",\"gy\",\"gz\",\"ax\",\"ay\",\"az\"]\n"
      "baro = [\"baro\"]",
      dir.path().string());
  r.run();
  std::vector<Timestamp> imu, baro;
  for (const auto& p : r.outputs("imu")) imu.push_back(p.timestamp());
  for (const auto& p : r.outputs("baro")) baro.push_back(p.timestamp());
  EXPECT_EQ(imu, (std::vector<Timestamp>{0, 10, 20, 40, 60, 70, 90, 100, 110, 120, 130, 150, 160, 170, 180}));
  EXPECT_EQ(baro, (std::vector<Timestamp>{0, 20, 60, 100, 120, 160, 180}));
  const auto& s = r.node_stats();
  EXPECT_EQ(count(s.skipped, "non-finite value"), 2u);
  EXPECT_EQ(count(s.skipped, "row does not parse"), 3u) << "0.2x, the empty time, the cut row";
  EXPECT_EQ(count(s.skipped, "timestamp went backwards"), 1u);
  EXPECT_EQ(count(s.skipped, "repeated timestamp"), 2u) << "the second row at 120 fills imu and baro again";
  EXPECT_NE(s.skipped_examples.at("non-finite value")[0].find("log.csv:5: column 'gx'"), std::string::npos)
      << s.skipped_examples.at("non-finite value")[0];
  EXPECT_NE(s.skipped_examples.at("timestamp went backwards")[0].find("log.csv:11"), std::string::npos);

  NodeRunner strict("type = \"csv_log\"\npath = \"log.csv\"\nbaro = [\"baro\"]\non_bad_input = \"fail\"",
                    dir.path().string());
  try {
    strict.run();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("row does not parse: " + log.string() + ":22"), std::string::npos)
        << "the cut row is found when the file is read: " << e.what();
  }
}

// A real PX4 log, damaged: cut inside a message, a NaN gyro sample, a timestamp that jumps back.
TEST(Faults, ULogCutMidRecordWithNanAndBackwardsSamplesKeepsEveryGoodSample) {
  SKYFIX_REQUIRE_DATA(data, "px4-ulog");
  TempDir dir("ulog_faults");
  const fs::path ulg = dir / "log.ulg";
  fs::copy_file(data / "sample_log_small.ulg", ulg);
  const ULog clean = ULog::read(ulg);
  const std::size_t imu_n = clean.topic("sensor_combined")->size();
  NodeRunner before("type = \"ulog\"\npath = \"log.ulg\"", dir.path().string());
  before.run();
  EXPECT_EQ(before.node_stats().skipped.size(), 0u) << before.stats().table();
  const std::size_t imu_clean = before.outputs("imu").size();
  EXPECT_EQ(imu_clean, imu_n);

  faults::ulog_set_field(ulg, "sensor_combined", 10, "gyro_rad[0]", std::nan(""));
  faults::ulog_set_field(ulg, "sensor_combined", 20, "timestamp",
                         double(clean.topic("sensor_combined")->timestamp_us(15)));
  faults::truncate_at(ulg, fs::file_size(ulg) - 7);  // inside the last message
  const ULog cut = ULog::read(ulg);
  EXPECT_GT(cut.truncated_at(), 0u);
  NodeRunner r("type = \"ulog\"\npath = \"log.ulg\"", dir.path().string());
  r.run();
  const auto& s = r.node_stats();
  EXPECT_EQ(count(s.skipped, "truncated record"), 1u) << r.stats().table();
  EXPECT_EQ(count(s.skipped, "non-finite value"), 1u) << r.stats().table();
  EXPECT_EQ(count(s.skipped, "timestamp went backwards"), 1u) << r.stats().table();
  const std::size_t imu_cut = cut.topic("sensor_combined")->size();
  EXPECT_EQ(r.outputs("imu").size(), imu_cut - 2) << "every good sample of what is left";
  for (const auto& p : r.outputs("imu")) ASSERT_TRUE(std::isfinite(p.get<msg::ImuSample>().gyro_radps.x()));
}

// A simulated flight damaged as a crash and a bad card would: a corrupt and an empty frame, a
// NaN IMU row, a row whose time jumps back, and a truth table cut mid-row.
TEST(Faults, DatasetSourceSkipsTheDamagedRecordsOfASimulatedFlight) {
  TempDir dir("dataset_faults");
  dir.write("sim.toml",
            "[world]\nsize_px = 512\n[flight]\nplan = \"hover\"\nhover_s = 3\n[camera]\nrate_hz = 2\n"
            "[output]\npath = \"ds\"\n");
  std::string log;
  ASSERT_EQ(testing::sh(kSkyfix + " simulate -q " + (dir / "sim.toml").string(), log), 0) << log;
  NodeRunner clean("type = \"dataset\"\npath = \"ds\"", dir.path().string());
  clean.run();
  ASSERT_EQ(clean.node_stats().skipped.size(), 0u) << clean.stats().table();
  const std::size_t frames = clean.outputs("image").size(), imu = clean.outputs("imu").size(),
                    truth = clean.outputs("truth").size();
  ASSERT_GE(frames, 6u);

  const CsvTable ft = CsvTable::read(dir / "ds" / "frames.csv");
  faults::corrupt_header(dir / "ds" / "frames" / ft.cell(1, 0));
  faults::make_empty(dir / "ds" / "frames" / ft.cell(3, 0));
  const fs::path sensors = dir / "ds" / "sensors.csv";
  faults::set_csv_cell(sensors, 40, "gx", "nan");
  faults::swap_csv_rows(sensors, 60, 61);
  faults::cut_last_csv_row(dir / "ds" / "truth.csv");
  NodeRunner r("type = \"dataset\"\npath = \"ds\"", dir.path().string());
  r.run();
  const auto& s = r.node_stats();
  EXPECT_EQ(count(s.skipped, "undecodable image"), 1u) << r.stats().table();
  EXPECT_EQ(count(s.skipped, "empty file"), 1u);
  EXPECT_EQ(count(s.skipped, "non-finite value"), 1u);
  EXPECT_EQ(count(s.skipped, "timestamp went backwards"), 1u);
  EXPECT_EQ(count(s.skipped, "row does not parse"), 1u);
  EXPECT_EQ(r.outputs("image").size(), frames - 2);
  EXPECT_EQ(r.outputs("imu").size(), imu - 2) << "the NaN row and the row that went back";
  EXPECT_EQ(r.outputs("truth").size(), truth - 1);
}

// A node that throws mid-run ends the run naming it, and every sink's file is complete: the
// track formats closed, the CSV in whole rows.
TEST(Faults, ANodeThatFailsMidRunLeavesEverySinkFileValid) {
  TempDir dir("sink_flush");
  dir.write("sim.toml",
            "[world]\nsize_px = 512\n[flight]\nplan = \"hover\"\nhover_s = 4\n[camera]\nrate_hz = 2\n"
            "[output]\npath = \"ds\"\n");
  std::string log;
  ASSERT_EQ(testing::sh(kSkyfix + " simulate -q " + (dir / "sim.toml").string(), log), 0) << log;
  dir.write(
      "p.toml", R"(
[[node]]
name = "ds"
type = "dataset"
path = "ds"
[[node]]
name = "boom"
type = "fail_at"
packet = 300
inputs = { in = "ds.imu" }
)" + [] {
        std::string s;
        for (const char* t : {"geojson", "kml", "gpx", "tum", "csv"})
          s += std::string("[[node]]\nname = \"") + t + "\"\ntype = \"" + t + "_sink\"\npath = \"out/track." + t +
               "\"\ninputs = { in = \"ds.truth\" }\n";
        return s;
      }());
  const testing::ShellResult run = testing::run_shell("cd " + dir.path().string() + " && " + kSkyfix + " run p.toml");
  EXPECT_EQ(run.code, 1) << run.output;
  EXPECT_NE(run.output.find("node 'boom' (fail_at) failed in process: failing on purpose at packet 300"),
            std::string::npos)
      << run.output;
  const std::string geojson = testing::read_file(dir / "out" / "track.geojson");
  ASSERT_FALSE(geojson.empty());
  EXPECT_EQ(geojson.substr(geojson.find_last_not_of(" \n") - 1, 2), "]}") << geojson.substr(geojson.size() - 80);
  const std::string kml = testing::read_file(dir / "out" / "track.kml");
  EXPECT_NE(kml.rfind("</kml>"), std::string::npos);
  const std::string gpx = testing::read_file(dir / "out" / "track.gpx");
  EXPECT_NE(gpx.rfind("</gpx>"), std::string::npos);
  const CsvTable csv = CsvTable::read(dir / "out" / "track.csv");  // throws on a partial row
  EXPECT_GT(csv.rows(), 0u);
  const auto features = [&] {
    std::size_t n = 0;
    for (std::size_t at = 0; (at = geojson.find("\"Feature\"", at)) != std::string::npos; ++at) ++n;
    return n;
  }();
  EXPECT_EQ(features, csv.rows()) << "the GeoJSON holds every estimate the CSV does";
}

TEST(Faults, OnBadInputIsCheckedAtItsLineAndTheExecutorDefaultAppliesToEveryNode) {
  TempDir dir("policy");
  dir.write("log.csv", "timestamp_ns,v\n10,1\n20,nan\n30,3\n");
  try {
    run_text(
        "[[node]]\nname = \"a\"\ntype = \"csv_log\"\npath = \"log.csv\"\nscalar = [\"v\"]\non_bad_input = \"ignore\"\n",
        dir);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("graph.toml:6:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("on_bad_input must be \"skip\""), std::string::npos) << e.what();
  }
  const std::string node_toml = "[[node]]\nname = \"a\"\ntype = \"csv_log\"\npath = \"log.csv\"\nscalar = [\"v\"]\n";
  EXPECT_EQ(count(node(run_text(node_toml, dir), "a").skipped, "non-finite value"), 1u);
  EXPECT_THROW(run_text("[executor]\non_bad_input = \"fail\"\n" + node_toml, dir), Error);
  EXPECT_NO_THROW(run_text("[executor]\non_bad_input = \"fail\"\n" + node_toml + "on_bad_input = \"skip\"\n", dir))
      << "a node's own key overrides the executor's";
}

}  // namespace skyfix

namespace skyfix {

// `skyfix validate` checks the files a pipeline names, with the config errors, in one pass.
TEST(Faults, ValidateReportsMissingUnreadableAndUnwritableFilesAtTheirLines) {
  TempDir dir("validate_files");
  dir.write("log.csv", "timestamp_ns,v\n10,1\n");
  dir.write("not_a_dir", "x");
  dir.write("map.tif", "not a raster");
  dir.write("p.toml", R"([[node]]
name = "log"
type = "csv_log"
path = "missing.csv"
scalar = ["v"]
[[node]]
name = "log2"
type = "csv_log"
path = "log.csv"
scalar = ["w"]
[[node]]
name = "camera"
type = "image_folder"
path = "not_a_dir"
[[node]]
name = "features"
type = "sift"
inputs = { image = "camera.image" }
[[node]]
name = "map"
type = "tile_matcher"
path = "map.tif"
inputs = { features = "features.features" }
[[node]]
name = "out"
type = "csv_sink"
path = "not_a_dir/sub/out.csv"
inputs = { in = "log2.scalar" }
[[node]]
name = "typo"
type = "null_sink"
inputs = { in = "log.scalar" }
colour = 3
)");
  const testing::ShellResult r = testing::run_shell(kSkyfix + " validate " + (dir / "p.toml").string());
  EXPECT_EQ(r.code, 2) << r.output;
  const std::string f = (dir / "p.toml").string();
  EXPECT_NE(r.output.find(f + ":4:8: error: parameter 'path' of node 'log' (csv_log): input file 'missing.csv' does "
                              "not exist (resolved: " + (dir / "missing.csv").string() + ")"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find(f + ":10:10: error: parameter 'scalar' of node 'log2' (csv_log): no column 'w' in " +
                          (dir / "log.csv").string()),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find(f + ":14:8: error: parameter 'path' of node 'camera' (image_folder): input folder "
                              "'not_a_dir' is a file, not a folder"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find(f + ":22:8: error: parameter 'path' of node 'map' (tile_matcher): cannot open raster"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find(f + ":27:8: error: parameter 'path' of node 'out' (csv_sink): output file "
                              "'not_a_dir/sub/out.csv' cannot be created: '" + (dir / "not_a_dir").string() +
                          "' is a file, not a folder"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find(f + ":33:10: error: unknown parameter 'colour'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("6 errors"), std::string::npos) << r.output;
}

}  // namespace skyfix

namespace skyfix {

// An estimate marked ok whose position is NaN is bad input to a sink: a GeoJSON NaN would
// make the whole file unreadable.
TEST(Faults, ASinkSkipsAnOkEstimateWithANanPosition) {
  TempDir dir("sink_nan");
  NodeRunner r("type = \"geojson_sink\"\npath = \"t.geojson\"", dir.path().string());
  for (int i = 0; i < 3; ++i) {
    msg::PoseEstimate p;
    p.status = msg::FixStatus::kOk;
    p.lat_deg = i == 1 ? std::nan("") : 47.0 + 1e-4 * i;
    p.lon_deg = -97.0;
    p.alt_m = 300;
    p.source = "test";
    r.feed("in", Timestamp(i + 1) * 1000000000, p);
  }
  r.run();
  EXPECT_EQ(count(r.node_stats().skipped, "non-finite position"), 1u) << r.stats().table();
  const std::string g = testing::read_file(dir / "t.geojson");
  std::size_t features = 0;
  for (std::size_t at = 0; (at = g.find("\"Feature\"", at)) != std::string::npos; ++at) ++features;
  EXPECT_EQ(features, 2u);
  EXPECT_EQ(g.find("nan"), std::string::npos) << g;
}

}  // namespace skyfix

namespace skyfix {

// The truncation check on real photos: every file of the shared photo sets passes as it is
// (DJI and senseFly JPEGs with EXIF thumbnails and XMP), and each cut copy is caught.
TEST(Faults, TheTruncationCheckPassesEveryRealPhotoAndCatchesTheirCutCopies) {
  SKYFIX_REQUIRE_DATA(data, "brighton-beach");
  const auto seneca = testing::shared_data("seneca");
  std::size_t n = 0;
  for (const fs::path& dir : {data, seneca.value_or(data)})
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      std::string ext = e.path().extension().string();
      for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (ext != ".jpg" && ext != ".jpeg") continue;
      const auto bytes = faults::read_bytes(e.path());
      ++n;
      EXPECT_EQ(image_truncation(bytes), "") << e.path();
      if (n % 10 == 1) {
        for (double keep : {0.5, 0.9, 0.99}) {
          EXPECT_EQ(image_truncation({bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(bytes.size() * keep)}),
                    "truncated image")
              << e.path() << " cut at " << keep;
        }
      }
    }
  EXPECT_GE(n, 18u);
}

}  // namespace skyfix
