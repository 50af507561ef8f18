// The ground plugin's stereo nodes as a user runs them: `skyfix train-mapper` on CSV logs, and
// cage_sim's geometric detections through stereo_sync, the triangulator and the track filter
// (the rendered pipelines: ground_pipeline_test.cc).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "skyfix/core/base/strings.h"
#include "skyfix/sensors/sim/cage.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/test/kit/node_runner.h"
#include "skyfix/test/kit/onnx_writer.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"
#include "skyfix/test/kit/track_eval.h"

namespace skyfix {
namespace {

// `skyfix train-mapper` on the simulated cage's synchronized pixels and its motion capture,
// written as a user's logs would be: one row per synced pair, mocap at 120 Hz.
TEST(GroundPlugins, TrainMapperLearnsTheCageFromCsvLogs) {
  testing::TempDir dir("train_mapper");
  sim::CageOptions o;
  o.duration_s = 30;
  o.clock_offset_s = {0, 0};
  const sim::CageSim s = sim::simulate_cage(o);
  std::ofstream px(dir / "pixels.csv");
  px << "time_s,cam0_x,cam0_y,cam1_x,cam1_y\n";
  const std::size_t n = s.frames.size() / 2;
  std::vector<const sim::CageFrame*> c0, c1;
  for (const auto& f : s.frames) (f.camera == 0 ? c0 : c1).push_back(&f);
  std::sort(c0.begin(), c0.end(), [](auto a, auto b) { return a->t_s < b->t_s; });
  std::sort(c1.begin(), c1.end(), [](auto a, auto b) { return a->t_s < b->t_s; });
  for (std::size_t k = 0; k < n; ++k) {
    auto cell = [](double v) { return std::isfinite(v) ? format_fixed(v, 3) : std::string(); };
    px << format_fixed(c0[k]->t_s, 6) << ',' << cell(c0[k]->pixel.x()) << ',' << cell(c0[k]->pixel.y()) << ','
       << cell(c1[k]->pixel.x()) << ',' << cell(c1[k]->pixel.y()) << "\n";
  }
  px.close();
  std::ofstream mc(dir / "mocap.csv");
  mc << "time_s,x,y,z\n";
  for (std::size_t k = 0; k < s.mocap_t.size(); ++k)
    mc << format_fixed(s.mocap_t[k], 6) << ',' << s.mocap_p[k].x() << ',' << s.mocap_p[k].y() << ',' << s.mocap_p[k].z()
       << "\n";
  mc.close();
  const std::string cmd = std::string(SKYFIX_BIN_DIR) + "/skyfix train-mapper --pixels " +
                          (dir / "pixels.csv").string() + " --mocap " + (dir / "mocap.csv").string() + " --out " +
                          (dir / "m" / "mapper.yml").string();
  const testing::ShellResult r = testing::run_shell(cmd);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "m" / "mapper.yml"));
  EXPECT_TRUE(std::filesystem::exists(dir / "m" / "mapper.json"));
  EXPECT_NE(r.output.find("(cam0, cam1)"), std::string::npos) << r.output;
  const auto at = r.output.find("test RMSE    ");
  ASSERT_NE(at, std::string::npos) << r.output;
  EXPECT_LT(std::stod(r.output.substr(at + 13)), 20.0) << r.output;  // mm, 1 px noise, 720 training pairs

  // A motion-capture log without z: the error names the file and the columns it has.
  std::ofstream(dir / "bad.csv") << "time_s,x,y\n0,1,2\n";
  const testing::ShellResult b = testing::run_shell(std::string(SKYFIX_BIN_DIR) + "/skyfix train-mapper --pixels " +
                                                    (dir / "pixels.csv").string() + " --mocap " +
                                                    (dir / "bad.csv").string() + " --out " + (dir / "x.yml").string());
  EXPECT_EQ(b.code, 1);
  EXPECT_NE(b.output.find("bad.csv: no 'z' (or z_m) column; it has time_s, x, y"), std::string::npos) << b.output;
}

// cage_sim's geometric detections (1 px noise, camera 1 exposing 8 ms before camera 0, camera
// 1 covered from 5 s to 6 s) through the online nodes, written as a user would write them.
std::string stereo_config(const testing::TempDir& dir, bool interpolate) {
  return R"(
[[node]]
name = "cage"
type = "cage_sim"
rig = ")" +
         std::string(SKYFIX_SOURCE_DIR) + R"(/configs/rigs/cage.toml"
render = false
duration_s = 15
phase_s = [0.0, 0.008]
occlusions = [1, 5.0, 6.0]

[[node]]
name = "sync"
type = "stereo_sync"
inputs = { cam0 = "cage.det0", cam1 = "cage.det1" }
sync_tolerance_s = 0.012
interpolate = )" +
         (interpolate ? "true" : "false") + R"(

[[node]]
name = "triangulate"
type = "triangulator"
rig = ")" +
         std::string(SKYFIX_SOURCE_DIR) + R"(/configs/rigs/cage.toml"
inputs = { pixels = "sync" }

[[node]]
name = "filter"
type = "track_filter"
inputs = { points = "triangulate", clock = "cage.det0" }

[[node]]
name = "points"
type = "csv_sink"
path = ")" +
         (dir / "points.csv").string() + R"("
inputs = { in = "triangulate" }

[[node]]
name = "track"
type = "csv_sink"
path = ")" +
         (dir / "track.csv").string() + R"("
inputs = { in = "filter" }

[[node]]
name = "truth"
type = "csv_sink"
path = ")" +
         (dir / "truth.csv").string() + R"("
inputs = { in = "cage.truth" }
)";
}

testing::ShellResult run_config(const testing::TempDir& dir, const std::string& text) {
  std::ofstream(dir / "stereo.toml") << text;
  return testing::run_shell(std::string(SKYFIX_BIN_DIR) + "/skyfix run " + (dir / "stereo.toml").string());
}

TEST(GroundPlugins, StereoNodesTriangulateTheCageAndPredictThroughAOneSecondOcclusion) {
  testing::TempDir dir("stereo_geometric"), raw("stereo_raw");
  const testing::ShellResult r = run_config(dir, stereo_config(dir, true));
  ASSERT_EQ(r.code, 0) << r.output;
  const testing::TrackErrors points = testing::track_errors(dir / "points.csv", dir / "truth.csv");
  const testing::TrackErrors track = testing::track_errors(dir / "track.csv", dir / "truth.csv");
  // The same frames, each camera's own pixel: 8 ms apart.
  ASSERT_EQ(run_config(raw, stereo_config(raw, false)).code, 0);
  const testing::TrackErrors unsynced = testing::track_errors(raw / "points.csv", raw / "truth.csv");
  EXPECT_GT(points.by_status.at("measured").size(), 400u);
  EXPECT_LT(points.rmse("measured"), 0.015) << "1 px noise, 0.72 m baseline: about 10 mm";
  EXPECT_LT(points.rmse("measured"), unsynced.rmse("measured")) << "bringing the frames to one time helps";
  // The triangulator's covariance (the Cramér–Rao bound at sigma_px = 1) predicts the error.
  double predicted = 0;
  for (const auto& row : points.rows) predicted += row.sigma_m * row.sigma_m;
  predicted = std::sqrt(predicted / static_cast<double>(points.rows.size()));
  EXPECT_NEAR(points.rmse("measured") / predicted, 1.0, 0.25) << "predicted " << predicted;
  EXPECT_LT(track.rmse("ok"), 0.015);
  // The occlusion: predicted and flagged from 0.1 s after the last point to the first point
  // after it, never lost; the track comes back at once.
  EXPECT_EQ(track.count("lost"), 0);
  EXPECT_GE(track.count("occluded"), 25);
  double first_ok_after = NAN, worst_z = 0;
  for (const auto& row : track.rows) {
    if (row.status == "occluded") {
      EXPECT_GT(row.t_s, 5.0);
      EXPECT_LT(row.t_s, 6.1);
      EXPECT_TRUE(std::isfinite(row.error_m)) << "a prediction carries a position";
      worst_z = std::max(worst_z, row.error_m / row.sigma_m);
    }
    if (row.status == "ok" && row.t_s > 6 && !std::isfinite(first_ok_after)) first_ok_after = row.t_s;
  }
  EXPECT_LT(first_ok_after, 6.1);
  // A second of constant velocity is off by decimetres as the drone turns; the prediction's
  // covariance says so.
  EXPECT_LT(worst_z, 3.0) << "the largest occluded error over its predicted sigma";
  // `skyfix eval` scores the track in the cage's local frame, with a picture; a lat/lon file
  // against it is refused.
  const testing::ShellResult e =
      testing::run_shell(std::string(SKYFIX_BIN_DIR) + "/skyfix eval --truth " + (dir / "truth.csv").string() +
                         " --est " + (dir / "track.csv").string());
  ASSERT_EQ(e.code, 0) << e.output;
  EXPECT_NE(e.output.find("ATE RMSE     0.0"), std::string::npos) << e.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "track.eval.png"));
  std::ofstream(dir / "geo.csv") << "timestamp_ns,lat,lon\n0,47.1,8.2\n";
  const testing::ShellResult m =
      testing::run_shell(std::string(SKYFIX_BIN_DIR) + "/skyfix eval --truth " + (dir / "geo.csv").string() +
                         " --est " + (dir / "track.csv").string());
  EXPECT_EQ(m.code, 1);
  EXPECT_NE(m.output.find("track.csv: x_m, y_m in a local frame, the other trajectory lat, lon"), std::string::npos)
      << m.output;
  std::printf(
      "triangulated %zu points: RMSE %.1f mm (predicted %.1f mm; each camera's own pixel: %.1f mm); track ok %.1f mm, "
      "occluded %d rows, RMSE %.0f mm, max %.0f mm, at most %.2f sigma\n",
      points.by_status.at("measured").size(), points.rmse("measured") * 1e3, predicted * 1e3,
      unsynced.rmse("measured") * 1e3, track.rmse("ok") * 1e3, track.count("occluded"), track.rmse("occluded") * 1e3,
      track.max("occluded") * 1e3, worst_z);
}

// dnn_detector in isolation on a network the test writes (test/kit/onnx_writer.h): a dark
// square moving across bright frames is found in each, at its centre, with the camera's id and
// the frame number; a frame with nothing dark enough gives no detection.
TEST(GroundPlugins, DnnDetectorFindsTheDarkSquareInEachFrame) {
  testing::TempDir dir("dnn_node");
  std::ofstream(dir / "blob.onnx", std::ios::binary) << testing::dark_blob_onnx(128, 96, 0.5f, 8);
  testing::NodeRunner r("type = \"dnn_detector\"\nmodel = \"" + (dir / "blob.onnx").string() +
                        "\"\ninput_width = 128\ninput_height = 96");
  for (int k = 0; k < 4; ++k) {
    msg::Image img;
    img.pixels = cv::Mat(480, 640, CV_8U, cv::Scalar(220));
    if (k != 2) img.pixels(cv::Rect(100 + 100 * k, 200, 40, 40)).setTo(cv::Scalar(20));
    img.camera_id = "cam1";
    r.feed("image", (k + 1) * 33'000'000, img);
  }
  r.run();
  const auto& out = r.outputs("detections");
  ASSERT_EQ(out.size(), 3u) << "frame 2 has no dark square (the centroid of nothing scores NaN)";
  const int frames[] = {0, 1, 3};
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto& d = out[i].get<msg::Detection2D>();
    EXPECT_EQ(d.camera_id, "cam1");
    EXPECT_EQ(d.frame, frames[i]);
    EXPECT_NEAR(d.x_px, 119.5 + 100 * frames[i], 1.0);
    EXPECT_NEAR(d.y_px, 219.5, 1.0);
    EXPECT_NEAR(d.score, 0.9, 1e-6);
  }
}

// Without sync_tolerance_s the two cameras' frames, 8 ms apart, never join: the run says so
// and says what to set.
TEST(GroundPlugins, StereoSyncWithoutAToleranceSaysWhatToSet) {
  testing::TempDir dir("stereo_no_tolerance");
  std::string text = stereo_config(dir, true);
  const std::string key = "sync_tolerance_s = 0.012\n";
  text.erase(text.find(key), key.size());
  const testing::ShellResult r = run_config(dir, text);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("sync: no set was joined: the cameras' frames never came within sync_tolerance_s"),
            std::string::npos)
      << r.output;
}

// A point without a covariance (a failed estimate) is skipped: it must not poison the filter.
TEST(GroundPlugins, TrackFilterSkipsAPointWithoutACovariance) {
  testing::NodeRunner r("type = \"track_filter\"");
  for (int k = 0; k < 5; ++k) {
    msg::Track3D p;
    p.position_m = Eigen::Vector3d(0.1 * k, 0, 1);
    p.covariance = Eigen::Matrix3d::Identity() * 1e-4;
    if (k == 2) p.covariance(0, 0) = NAN;
    r.feed("points", (k + 1) * 33'000'000, p);
  }
  r.run();
  // Without a clock it emits at every point; at the skipped one, the prediction.
  const auto& out = r.outputs("track");
  ASSERT_EQ(out.size(), 5u);
  for (std::size_t k = 0; k < out.size(); ++k) {
    const auto& t = out[k].get<msg::Track3D>();
    EXPECT_EQ(t.status, "ok");
    ASSERT_TRUE(t.position_m.allFinite()) << k;
    EXPECT_NEAR(t.position_m.x(), 0.1 * k, 0.03) << k;
  }
}

TEST(GroundPlugins, StereoSyncRefusesCameraPortsWithAGap) {
  testing::NodeRunner r("type = \"stereo_sync\"");
  msg::Detection2D d;
  r.feed("cam0", 1000, d).feed("cam1", 1000, d).feed("cam3", 1000, d);
  try {
    r.run();
    FAIL() << "cam3 without cam2 ran";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("cam3 is connected and cam2 is not"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace skyfix
