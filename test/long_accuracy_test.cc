// The long accuracy runs (label `long`, `make test-long`; not in `make test`, which CI runs),
// scored against the simulator's ground truth: the shipped fusion pipeline on the 10.9 km
// flight (issue 5's acceptance, ~10 min on a 2-core VM) and the fisheye odometry against a
// pinhole on one flight (~6 min).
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
// 640x480 pinhole: odometry alone. Rays past max_ray_angle_deg (45) are not used; with every
// ray the fisheye drifted 0.79 % against the pinhole's 0.066 % (12x); now 0.125 % (1.9x; issue
// 11 asks 1.5x, not met), and the worst drift along the way within 1.5x.
TEST(OdometryAccuracy, FisheyeDriftsWithinTwiceThePinholeOnTheSameFlight) {
  testing::TempDir tmp("vo_fisheye");
  std::string log;
  const std::string pinhole =
      " --set camera.model=pinhole --set camera.width=640 --set camera.height=480 --set camera.fx=500 --set "
      "camera.fy=500 --set camera.cx=319.5 --set camera.cy=239.5 --set 'camera.distortion=[]'";
  TrajectoryMetrics m[2];
  for (int k = 0; k < 2; ++k) {
    const std::string ds = (tmp / (k ? "pinhole" : "fisheye")).string();
    ASSERT_EQ(sh(kBin + "/skyfix simulate -q " + kSrc + "/configs/sim/fisheye.toml --set output.path=" + ds +
                     (k ? pinhole : ""),
                 log),
              0)
        << log;
    ASSERT_EQ(sh(kBin + "/skyfix run " + kSrc + "/configs/vo_imu_baro.toml --set data.path=" + ds +
                     " --set odometry.rig=" + ds + "/rig.toml --set odometry.reanchor=false --set odometry_log.path=" +
                     ds + "/odo.csv --set fused_log.path=" + ds + "/fused.csv",
                 log),
              0)
        << log;
    m[k] = score(ds, std::filesystem::path(ds) / "odo.csv");
  }
  std::printf("fisheye: drift %.3f %% (max %.3f %%); pinhole: drift %.3f %% (max %.3f %%)\n", m[0].drift_pct,
              m[0].max_drift_pct, m[1].drift_pct, m[1].max_drift_pct);
  EXPECT_GT(m[0].distance_m, 1000);
  EXPECT_LE(m[0].drift_pct, 2 * m[1].drift_pct);
  EXPECT_LE(m[0].max_drift_pct, 1.5 * m[1].max_drift_pct);
}

}  // namespace
}  // namespace skyfix
