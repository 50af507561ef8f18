// The ground plugin as a user runs it: configs/ground/multiview.toml over a data set folder in
// the upstream layout, written here from a simulated flight (test/kit/ground_scene.h).
#include <gtest/gtest.h>

#include <fstream>

#include "skyfix/core/base/strings.h"
#include "skyfix/sensors/sim/cage.h"
#include "skyfix/test/kit/ground_scene.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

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

TEST(GroundPlugins, MultiviewConfigReconstructsADataSetFolderAndReportsTheSync) {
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
  EXPECT_EQ(line, "frame,time_s,east_m,north_m,up_m,distance_m");
  int rows = 0;
  double worst = 0;
  while (std::getline(csv, line)) {
    ++rows;
    worst = std::max(worst, std::stod(split(line, ',').back()));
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

TEST(GroundPlugins, MultiviewLabelsNamesAMissingCalibration) {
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

}  // namespace
}  // namespace skyfix
