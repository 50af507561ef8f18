// The long accuracy runs (label `long`, `make test-long`; not in `make test`, which CI runs),
// scored against the simulator's ground truth: the shipped fusion pipeline on the 10.9 km
// flight (the odometry's accuracy targets, ~10 min on a 2-core VM) and the fisheye odometry against a
// pinhole on five seeds of one flight (~5 min).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "skyfix/core/base/time.h"
#include "skyfix/estimators/evaluation/trajectory.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/sim/trajectory.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"
#include "skyfix/test/kit/trajectory.h"

namespace skyfix {
namespace {

const std::string kBin = SKYFIX_BIN_DIR;
const std::string kSrc = SKYFIX_SOURCE_DIR;

using testing::sh;

using testing::score;

// 10.9 km, GNSS lost at t = 60 s for 5 minutes and back with a 200 m spoofing offset to the end;
// odometry on every frame, visual GPS at 2 Hz, GNSS checked against visual GPS.
TEST(FusionAccuracy, TenKilometresBoundedThroughOutageAndSpoofing) {
  testing::TempDir tmp("fusion10km");
  std::string log;
  ASSERT_EQ(sh(kBin + "/skyfix simulate -q " + kSrc + "/configs/sim/long-flight.toml --set output.path=" +
                   (tmp / "ds").string(),
               log),
            0)
      << log;
  const std::string ds = (tmp / "ds").string();
  ASSERT_EQ(sh(kBin + "/skyfix run " + kSrc + "/configs/vgps_vo_fusion.toml --set data.path=" + ds +
                   " --set odometry.rig=" + ds + "/rig.toml --set map.path=" + ds +
                   "/world.tif --set vgps_log.path=" + (tmp / "vgps.csv").string() +
                   " --set odometry_log.path=" + (tmp / "odo.csv").string() +
                   " --set fused_log.path=" + (tmp / "fused.csv").string(),
               log),
            0)
      << log;
  const TrajectoryMetrics v = score(tmp / "ds", tmp / "vgps.csv");
  const TrajectoryMetrics f = score(tmp / "ds", tmp / "fused.csv");
  const TrajectoryMetrics o = score(tmp / "ds", tmp / "odo.csv");
  ASSERT_GT(f.distance_m, 10000);
  // After the filter's first 10 s (it starts from one GNSS fix, 1.5 m sigma, until visual GPS
  // pulls it in), against the visual GPS median.
  // Seconds into the flight: the dataset's clock starts at [flight] start_utc (the default).
  const Timestamp start = *parse_iso8601_utc(sim::FlightPlanOptions{}.start_utc);
  double worst = 0, worst_after_spoof = 0;
  std::vector<double> first, last;
  for (std::size_t i = 0; i < f.times.size(); ++i) {
    const double t = (f.times[i] - start) * 1e-9, d = f.distances_m[i];
    if (t >= 10) worst = std::max(worst, f.errors_m[i]);
    if (t >= 360) worst_after_spoof = std::max(worst_after_spoof, f.errors_m[i]);
    if (d < f.distance_m / 3) first.push_back(f.errors_m[i]);
    if (d > 2 * f.distance_m / 3) last.push_back(f.errors_m[i]);
  }
  auto rms = [](const std::vector<double>& e) {
    double s = 0;
    for (double x : e) s += x * x;
    return std::sqrt(s / std::max<std::size_t>(1, e.size()));
  };
  std::printf("visual GPS median %.3f m; fused max %.3f m (after 10 s), %.3f m after the spoof began; RMSE first "
              "third %.3f m, last third %.3f m; odometry anchored on GNSS: %.1f m\n",
              v.p50_m, worst, worst_after_spoof, rms(first), rms(last), o.final_error_m);
  EXPECT_LE(worst, 3 * v.p50_m);
  EXPECT_LE(rms(last), 1.5 * rms(first)) << "the error grows with distance";
  // The spoof was real (the odometry, which trusts GNSS, followed it), and the filter flagged it.
  EXPECT_GT(o.final_error_m, 150);
  EXPECT_LE(worst_after_spoof, 3 * v.p50_m);
  EXPECT_NE(log.find("GNSS flagged"), std::string::npos) << log;
  const CsvTable fused = CsvTable::read(tmp / "fused.csv");
  const int reason = fused.require_column("reason"), ts = fused.require_column("timestamp_ns");
  int flagged = 0, after = 0;
  for (std::size_t r = 0; r < fused.rows(); ++r)
    if (*fused.integer(r, ts) - start > 361e9) {
      ++after;
      flagged += fused.cell(r, reason).find("GNSS flagged") != std::string::npos;
    }
  EXPECT_EQ(flagged, after) << "GNSS stays flagged while it is spoofed";
}

// The same Z flight (configs/sim/fisheye.toml) with its Kannala-Brandt fisheye and with a
// 640x480 pinhole: odometry alone, on five seeds of the sensor errors. Rays past
// max_ray_angle_deg (45) are not used, and the fisheye's tracker is given the rig so that it
// keeps its 300 tracks inside that cone (without: 56 of them, the median pair's inliers).
// The end-of-flight drift of one flight is one draw of a random walk, led by the attitude and
// barometer errors both cameras share (seed 1 alone: fisheye 0.126 %, pinhole 0.069 %;
// seed 2: 0.136 % and 0.182 %), so the seeds' means are compared; and the cameras' own part,
// the relative error over 100 m.
TEST(OdometryAccuracy, FisheyeDriftsWithinOneAndAHalfTimesThePinholeOnTheSameFlights) {
  testing::TempDir tmp("vo_fisheye");
  const std::string pinhole =
      " --set camera.model=pinhole --set camera.width=640 --set camera.height=480 --set camera.fx=500 --set "
      "camera.fy=500 --set camera.cx=319.5 --set camera.cy=239.5 --set 'camera.distortion=[]'";
  constexpr int kSeeds = 5;
  double drift[2] = {0, 0}, max_drift[2] = {0, 0}, rpe[2] = {0, 0};
  for (int seed = 1; seed <= kSeeds; ++seed) {
    std::string cmd[2], ds[2], log;
    for (int k = 0; k < 2; ++k) {  // both cameras at once: one per core
      ds[k] = (tmp / ((k ? "pinhole" : "fisheye") + std::to_string(seed))).string();
      cmd[k] = "(" + kBin + "/skyfix simulate -q " + kSrc + "/configs/sim/fisheye.toml --set output.path=" + ds[k] +
               " --set output.seed=" + std::to_string(seed) + (k ? pinhole : "") + " && " + kBin + "/skyfix run " +
               kSrc + "/configs/vo_imu_baro.toml --set data.path=" + ds[k] + " --set odometry.rig=" + ds[k] +
               "/rig.toml" + (k ? "" : " --set tracker.rig=" + ds[k] + "/rig.toml") +
               " --set odometry.reanchor=false --set odometry_log.path=" + ds[k] + "/odo.csv --set fused_log.path=" +
               ds[k] + "/fused.csv) > " + ds[k] + ".log 2>&1";
    }
    ASSERT_EQ(sh(cmd[0] + " & p=$!; " + cmd[1] + "; b=$?; wait $p && [ $b = 0 ] || { cat " + ds[0] + ".log " + ds[1] +
                     ".log; exit 1; }",
                 log),
              0)
        << log;
    for (int k = 0; k < 2; ++k) {
      const TrajectoryMetrics m = score(ds[k], std::filesystem::path(ds[k]) / "odo.csv");
      ASSERT_GT(m.distance_m, 1000) << ds[k];
      std::printf("seed %d %s: drift %.3f %% (max %.3f %%), RPE 100 m %.3f %%\n", seed, k ? "pinhole" : "fisheye",
                  m.drift_pct, m.max_drift_pct, m.rpe_mean_pct);
      drift[k] += m.drift_pct / kSeeds;
      max_drift[k] += m.max_drift_pct / kSeeds;
      rpe[k] += m.rpe_mean_pct / kSeeds;
    }
  }
  std::printf("mean over %d seeds: fisheye drift %.3f %% (max %.3f %%, RPE %.3f %%); pinhole %.3f %% (%.3f %%, %.3f %%)\n",
              kSeeds, drift[0], max_drift[0], rpe[0], drift[1], max_drift[1], rpe[1]);
  EXPECT_LE(drift[0], 1.5 * drift[1]);
  EXPECT_LE(max_drift[0], 1.5 * max_drift[1]);
  EXPECT_LE(rpe[0], 1.5 * rpe[1]);
}

}  // namespace
}  // namespace skyfix
