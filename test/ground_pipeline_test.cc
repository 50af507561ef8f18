// The ground tracker's pipelines as a user runs them, over whole simulated runs (label
// accuracy: not under the sanitizers):
//   - configs/ground/multiview.toml over a data set folder in the upstream layout, written here
//     from a simulated flight (test/kit/ground_scene.h);
//   - configs/ground/stereo_triangulate.toml and stereo_svr.toml on the rendered cage.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <random>

#include "skyfix/core/base/strings.h"
#include "skyfix/sensors/sim/cage.h"
#include "skyfix/test/kit/ground_scene.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"
#include "skyfix/test/kit/track_eval.h"

namespace skyfix {
namespace {

// cameras.txt, detections/, calibration/, trajectory/rtk.txt and camera-locations/campos.txt,
// the survey's rows in the order `rows` (not the cameras' order).
void write_dataset(const std::filesystem::path& dir, const std::vector<testing::SimCamera>& cams,
                   const std::vector<MultiviewView>& views, const std::vector<int>& rows) {
  namespace fs = std::filesystem;
  fs::create_directories(dir / "detections");
  fs::create_directories(dir / "trajectory");
  fs::create_directories(dir / "camera-locations");
  std::ofstream list(dir / "cameras.txt");
  for (std::size_t c = 0; c < cams.size(); ++c) {
    const std::string device = "sim_" + cams[c].id;
    list << cams[c].id << " - " << device << "\n";
    fs::create_directories(dir / "calibration" / device);
    const auto& m = *cams[c].model;
    const auto d = m.distortion();
    std::ofstream(dir / "calibration" / device / (device + ".json"))
        << "{\"K-matrix\": [[" << m.fx() << ", 0, " << m.cx() << "], [0, " << m.fy() << ", " << m.cy()
        << "], [0, 0, 1]],\n \"distCoeff\": [" << d[0] << ", " << d[1] << ", " << d[2] << ", " << d[3] << ", " << d[4]
        << "],\n \"fps\": " << cams[c].fps << ",\n \"resolution\": [" << m.width() << ", " << m.height() << "]}\n";
    std::ofstream f(dir / "detections" / (cams[c].id + ".txt"));
    f << " frame no.            x            y\n";
    for (std::size_t k = 0; k < views[c].pixels.size(); ++k) {
      const auto& p = views[c].pixels[k];
      f << k + 1 << ".000000 " << (std::isfinite(p.x()) ? format_fixed(p.x(), 4) + " " + format_fixed(p.y(), 4) : "0 0")
        << "\n";
    }
  }
  std::ofstream rtk(dir / "trajectory" / "rtk.txt");
  rtk << "# simulated GT_ENU\n";
  for (double t = 0; t < 130; t += 0.2) {
    const Eigen::Vector3d p = testing::flight(t);
    rtk << p.x() << " " << p.y() << " " << p.z() << "\n";
  }
  std::ofstream campos(dir / "camera-locations" / "campos.txt");
  for (int r : rows) campos << cams[r].centre.x() << " " << cams[r].centre.y() << " " << cams[r].centre.z() << "\n";
}

TEST(GroundPipeline, MultiviewConfigReconstructsADataSetFolderAndReportsTheSync) {
  testing::TempDir dir("multiview");
  const auto cams = testing::cameras();
  const auto views = testing::render(cams, 120, 1.0, 11);
  write_dataset(dir / "data", cams, views, {2, 0, 3, 1});
  const auto out = dir / "out" / "trajectory.csv";
  const testing::ShellResult r =
      testing::run_shell(std::string(SKYFIX_BIN_DIR) + "/skyfix run " + SKYFIX_SOURCE_DIR +
                         "/configs/ground/multiview.toml --set labels.path=" + (dir / "data").string() +
                         " --set trajectory.path=" + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  // The trajectory, its report and its picture, where the log says.
  for (const char* ext : {".csv", ".json", ".png"}) {
    auto f = out;
    f.replace_extension(ext);
    EXPECT_TRUE(std::filesystem::exists(f)) << f;
    EXPECT_NE(r.output.find(f.string()), std::string::npos) << r.output;
  }
  std::ifstream csv(out);
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "frame,time_s,east_m,north_m,up_m,distance_m,time_error_m");
  int rows = 0;
  double worst = 0;
  while (std::getline(csv, line)) {
    ++rows;
    worst = std::max(worst, std::stod(split(line, ',')[5]));
  }
  EXPECT_GT(rows, 2000);
  EXPECT_LT(worst, 1.0);
  std::ifstream js(std::filesystem::path(out).replace_extension(".json"));
  const std::string report((std::istreambuf_iterator<char>(js)), std::istreambuf_iterator<char>());
  // The survey's rows were shuffled: the report says which row is which camera.
  EXPECT_NE(report.find("\"id\": \"a\""), std::string::npos);
  EXPECT_NE(report.find("\"survey_row\": 2"), std::string::npos) << report;  // camera a is row 2
  EXPECT_NE(report.find("\"metric\": true"), std::string::npos);
  EXPECT_NE(r.output.find("the rows do not follow the camera order"), std::string::npos) << r.output;
}

// A researcher's mistake: every camera's labels file is a copy of one camera's. Nothing about the
// scene can be measured from it; the run must fail and say why, never report a distance.
testing::ShellResult run_copied(const std::string& name, double noise_px) {
  testing::TempDir dir(name);
  const auto cams = testing::cameras();
  auto views = testing::render(cams, 120, 1.0, 13);
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, noise_px);
  for (auto& v : views) {
    v.pixels = views[0].pixels;
    if (noise_px > 0)
      for (auto& p : v.pixels) p += Eigen::Vector2d(n(rng), n(rng));
  }
  write_dataset(dir / "data", cams, views, {0, 1, 2, 3});
  std::filesystem::remove_all(dir / "data" / "camera-locations");
  return testing::run_shell(std::string(SKYFIX_BIN_DIR) + "/skyfix run " + SKYFIX_SOURCE_DIR +
                            "/configs/ground/multiview.toml --set labels.path=" + (dir / "data").string() +
                            " --set trajectory.path=" + (dir / "t.csv").string());
}

TEST(GroundPipeline, MultiviewRefusesOneCamerasLabelsCopiedIntoAll) {
  const testing::ShellResult r = run_copied("multiview_copied", 0);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("cameras 'a' and 'b' have the same labels, frame for frame"), std::string::npos) << r.output;
}

// The same copies with 1 px of noise each, so that no two files are equal: the reconstruction
// itself must be refused, and no distance reported.
TEST(GroundPipeline, MultiviewRefusesAReconstructionThatCollapses) {
  const testing::ShellResult r = run_copied("multiview_collapse", 1.0);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("explains"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("distance to the reference track median"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("at the same time as the reference track"), std::string::npos) << r.output;
}

// The acceptance field: seven cameras of mixed lenses (pinhole and fisheye) and frame rates (25,
// 29.97, 30, 50, 59.94, 60 fps) started at random, no survey, 30 s rendered and labelled by the
// blob detector (skyfix cage-dataset), reconstructed by the shipped config, scored at the same
// time against the truth's time-stamped track.
TEST(GroundPipeline, MultiviewReconstructsARenderedSevenCameraFieldWithMixedFrameRates) {
  testing::TempDir dir("multiview_field7");
  const std::string bin = std::string(SKYFIX_BIN_DIR) + "/skyfix ";
  const testing::ShellResult sim = testing::run_shell(bin + "cage-dataset --rig " + SKYFIX_SOURCE_DIR +
                                                      "/configs/rigs/field7.toml --duration-s 30 --seed 4 --out " +
                                                      (dir / "field7").string());
  ASSERT_EQ(sim.code, 0) << sim.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "field7" / "camera-locations"));
  const auto out = dir / "out" / "field7.csv";
  const testing::ShellResult r = testing::run_shell(bin + "run " + SKYFIX_SOURCE_DIR +
                                                    "/configs/ground/multiview.toml --set labels.path=" +
                                                    (dir / "field7").string() + " --set trajectory.path=" + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream csv(out);
  std::string line;
  std::getline(csv, line);
  std::vector<double> at_time;
  while (std::getline(csv, line)) {
    const auto cells = split(line, ',');
    if (cells.size() == 7 && !cells[6].empty()) at_time.push_back(std::stod(cells[6]));
  }
  ASSERT_GT(at_time.size(), 800u);
  std::sort(at_time.begin(), at_time.end());
  std::ifstream js(std::filesystem::path(out).replace_extension(".json"));
  const std::string report((std::istreambuf_iterator<char>(js)), std::istreambuf_iterator<char>());
  const auto traj = report.find("\"trajectory\": {");
  ASSERT_NE(traj, std::string::npos) << report;
  const auto key = report.find("\"reprojection_rms_px\": ", traj);
  const double rms = std::stod(report.substr(key + 23));
  std::printf("field7 rendered, 30 s: %zu points, at the same time median %.3f m, p90 %.3f m; reprojection %.2f px\n",
              at_time.size(), at_time[at_time.size() / 2], at_time[at_time.size() * 9 / 10], rms);
  EXPECT_LT(at_time[at_time.size() / 2], 0.05);  // measured 0.013 m; the issue asks 0.2 m
  EXPECT_LT(rms, 2.0);
  EXPECT_EQ(report.find("\"posed\": false"), std::string::npos) << report;  // all seven
  EXPECT_NE(report.find("\"time_stamps\": true"), std::string::npos);
}

TEST(GroundPipeline, MultiviewLabelsNamesAMissingCalibration) {
  testing::TempDir dir("multiview_bad");
  const auto cams = testing::cameras();
  const auto views = testing::render(cams, 20, 1.0, 12);
  write_dataset(dir / "data", cams, views, {0, 1, 2, 3});
  std::filesystem::remove_all(dir / "data" / "calibration" / "sim_b");
  const testing::ShellResult r =
      testing::run_shell(std::string(SKYFIX_BIN_DIR) + "/skyfix run " + SKYFIX_SOURCE_DIR +
                         "/configs/ground/multiview.toml --set labels.path=" + (dir / "data").string() +
                         " --set trajectory.path=" + (dir / "t.csv").string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("cameras.txt:2: no calibration for device 'sim_b'"), std::string::npos) << r.output;
}

std::string skyfix_run(const std::string& config) {
  return std::string(SKYFIX_BIN_DIR) + "/skyfix run " + SKYFIX_SOURCE_DIR + "/configs/ground/" + config;
}

// The shipped triangulation config as a user runs it, 25 s of its flight: rendered frames, the
// blob detectors, the engine's sync, the triangulator and the track filter, against the truth;
// camera 1 is covered from 20 s to 21 s.
TEST(GroundPipeline, StereoTriangulateConfigTracksTheRenderedCageThroughAnOcclusion) {
  testing::TempDir dir("stereo_triangulate");
  const testing::ShellResult r =
      testing::run_shell(skyfix_run("stereo_triangulate.toml") + " --set cage.duration_s=25 --set track.path=" +
                         (dir / "track.csv").string() + " --set points.path=" + (dir / "points.csv").string() +
                         " --set truth.path=" + (dir / "truth.csv").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const testing::TrackErrors points = testing::track_errors(dir / "points.csv", dir / "truth.csv");
  const testing::TrackErrors track = testing::track_errors(dir / "track.csv", dir / "truth.csv");
  const std::size_t n = points.by_status.at("measured").size();
  std::printf("rendered cage, triangulation: %zu points, RMSE %.1f mm, max %.1f mm; track ok %.1f mm; %d occluded\n", n,
              points.rmse("measured") * 1e3, points.max("measured") * 1e3, track.rmse("ok") * 1e3,
              track.count("occluded"));
  EXPECT_GT(n, 0.95 * 24 * 30) << "a point for nearly every instant both cameras see the drone";
  EXPECT_LT(points.rmse("measured"), 0.015);
  EXPECT_LT(track.rmse("ok"), 0.015);
  EXPECT_EQ(track.count("lost"), 0);
  EXPECT_GE(track.count("occluded"), 25);
  for (const auto& row : track.rows)
    if (row.status == "occluded") {
      EXPECT_GT(row.t_s, 20.0);
      EXPECT_LT(row.t_s, 21.1);
    }
}

// The seed's protocol on the rendered cage: a training flight recorded by cage_record.toml,
// `skyfix train-mapper` with the seed's settings (80/20 split), then stereo_svr.toml with that
// model on the same flight's frames.
TEST(GroundPipeline, SvrOnTheRenderedCageMeetsTheSeedsTenMillimetres) {
  testing::TempDir dir("stereo_svr");
  std::string log;
  ASSERT_EQ(testing::sh(skyfix_run("cage_record.toml") + " --set cage.duration_s=30 --set cage.seed=2" +
                            " --set 'cage.occlusions=[]' --set pixels.path=" + (dir / "pixels.csv").string() +
                            " --set mocap.path=" + (dir / "mocap.csv").string(),
                        log),
            0)
      << log;
  const testing::ShellResult t = testing::run_shell(
      std::string(SKYFIX_BIN_DIR) + "/skyfix train-mapper --pixels " + (dir / "pixels.csv").string() + " --mocap " +
      (dir / "mocap.csv").string() + " --out " + (dir / "svr.yml").string());
  ASSERT_EQ(t.code, 0) << t.output;
  const auto at = t.output.find("test RMSE    ");
  ASSERT_NE(at, std::string::npos) << t.output;
  const double rmse_mm = std::stod(t.output.substr(at + 13));
  std::printf("rendered cage, SVR: test RMSE %.1f mm\n", rmse_mm);
  EXPECT_LT(rmse_mm, 10.0) << t.output;
  EXPECT_NE(t.output.find("(cam0, cam1)"), std::string::npos) << "cam2, cam3 are empty columns: left out";

  // The node: the model on the pipeline's own pairs reproduces the training flight.
  const testing::ShellResult r = testing::run_shell(
      skyfix_run("stereo_svr.toml") + " --set cage.duration_s=30 --set cage.seed=2 --set 'cage.occlusions=[]'" +
      " --set svr.model=" + (dir / "svr.yml").string() + " --set track.path=" + (dir / "track.csv").string() +
      " --set points.path=" + (dir / "points.csv").string() + " --set truth.path=" + (dir / "truth.csv").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const testing::TrackErrors points = testing::track_errors(dir / "points.csv", dir / "truth.csv");
  std::printf("rendered cage, SVR node on its training flight: RMSE %.1f mm\n", points.rmse("measured") * 1e3);
  EXPECT_LT(points.rmse("measured"), 0.010);
}

}  // namespace
}  // namespace skyfix
