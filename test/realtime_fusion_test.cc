// The deployment mode as right as replay: the shipped fusion config on the default
// simulated flight, in the realtime executor at live speed, against replay on the same data.
// Runs serially (ctest RUN_SERIAL): its sources are paced by the wall clock, so the flight's
// two survey lines are cut to 300 m (75 s of flight instead of 150 s) to keep CI short; the
// full flight's figures are in docs/results.md (the same test with kFlight empty).
#include <gtest/gtest.h>

#include <cstdio>
#include <regex>

#include "skyfix/estimators/evaluation/trajectory.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

const std::string kBin = SKYFIX_BIN_DIR;
const std::string kSrc = SKYFIX_SOURCE_DIR;
const std::string kFlight = " --set flight.length_m=300";  // the default flight's lines, halved

struct FusionRun {
  TrajectoryMetrics fused;
  std::size_t fused_rows = 0, odometry_rows = 0;
  int gnss_flagged_rows = 0;
  std::string log;
};

FusionRun run_fusion(const std::filesystem::path& ds, const std::filesystem::path& out, const std::string& executor) {
  FusionRun r;
  const std::string cmd = kBin + "/skyfix run " + kSrc + "/configs/vgps_vo_fusion.toml --stats --set data.path=" +
                          ds.string() + " --set odometry.rig=" + (ds / "rig.toml").string() +
                          " --set map.path=" + (ds / "world.tif").string() + " --set vgps_log.path=" +
                          (out / "vgps.csv").string() + " --set odometry_log.path=" + (out / "odo.csv").string() +
                          " --set fused_log.path=" + (out / "fused.csv").string() + executor;
  const testing::ShellResult s = testing::run_shell(cmd);
  r.log = s.output;
  EXPECT_EQ(s.code, 0) << s.output;
  int zone = 0;
  const auto truth = read_trajectory_csv(ds / "truth.csv", zone);
  r.fused = evaluate_trajectory(truth, read_trajectory_csv(out / "fused.csv", zone));
  const CsvTable fused = CsvTable::read(out / "fused.csv");
  r.fused_rows = fused.rows();
  r.odometry_rows = CsvTable::read(out / "odo.csv").rows();
  const int reason = fused.require_column("reason");
  for (std::size_t i = 0; i < fused.rows(); ++i)
    r.gnss_flagged_rows += fused.cell(i, reason).find("GNSS flagged") != std::string::npos;
  return r;
}

class RealtimeFusion : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir("realtime_fusion");
    const testing::ShellResult s = testing::run_shell(kBin + "/skyfix simulate -q " + kSrc +
                                                      "/configs/sim/default.toml --set output.path=" +
                                                      (dir_->path() / "ds").string() + kFlight);
    ASSERT_EQ(s.code, 0) << s.output;
    std::filesystem::create_directories(dir_->path() / "replay");
    replay_ = new FusionRun(run_fusion(dir_->path() / "ds", dir_->path() / "replay", ""));
  }
  static void TearDownTestSuite() {
    delete replay_;
    delete dir_;
  }
  void expect_as_right_as_replay(const std::string& name, const std::string& executor) {
    const auto out = dir_->path() / name;
    std::filesystem::create_directories(out);
    const FusionRun rt = run_fusion(dir_->path() / "ds", out, executor);
    std::printf("%s: ATE %.3f m (replay %.3f m), %zu fused poses (replay %zu), %zu odometry poses\n", name.c_str(),
                rt.fused.ate_rmse_m, replay_->fused.ate_rmse_m, rt.fused_rows, replay_->fused_rows, rt.odometry_rows);
    EXPECT_LE(rt.fused.ate_rmse_m, 1.2 * replay_->fused.ate_rmse_m);
    EXPECT_EQ(rt.gnss_flagged_rows, 0) << "genuine GNSS flagged";
    // Every displacement used: the fusion emits one pose per displacement it received, the
    // odometry one per frame, and no odometry input was dropped.
    EXPECT_EQ(rt.fused_rows, rt.odometry_rows);
    EXPECT_EQ(rt.log.find("queue full on 'odometry'"), std::string::npos) << rt.log;
    EXPECT_EQ(rt.log.find("queue full on 'matches'"), std::string::npos) << rt.log;
  }
  static testing::TempDir* dir_;
  static FusionRun* replay_;
};
testing::TempDir* RealtimeFusion::dir_ = nullptr;
FusionRun* RealtimeFusion::replay_ = nullptr;

TEST_F(RealtimeFusion, LiveSpeedTwoThreadsIsAsRightAsReplay) {
  expect_as_right_as_replay("speed1", " --set executor.type=realtime --set executor.speed=1 --set executor.threads=2");
}

TEST_F(RealtimeFusion, DoubleSpeedOneThreadIsAsRightAsReplay) {
  expect_as_right_as_replay("speed2", " --set executor.type=realtime --set executor.speed=2 --set executor.threads=1");
}

}  // namespace
}  // namespace skyfix
