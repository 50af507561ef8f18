// The shipped odometry and fusion pipelines on simulated flights, run as users run them, and
// scored against the simulator's ground truth (the odometry's accuracy targets, docs/results.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <map>
#include <set>
#include <vector>

#include "skyfix/core/geo/geodesy.h"
#include "skyfix/estimators/evaluation/trajectory.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/test/kit/data.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"
#include "skyfix/test/kit/trajectory.h"

namespace skyfix {
namespace {

using testing::sh;

const std::string kBin = SKYFIX_BIN_DIR;
const std::string kSrc = SKYFIX_SOURCE_DIR;

void simulate(const std::string& config, const std::filesystem::path& out) {
  std::string log;
  ASSERT_EQ(sh(kBin + "/skyfix simulate -q " + kSrc + "/configs/sim/" + config + " --set output.path=" + out.string(), log),
            0)
      << log;
}

using testing::score;

// 2 km at 100 m above ground with the simulator's default IMU, barometer and attitude errors:
// odometry alone, anchored at the first GNSS fix only.
TEST(OdometryAccuracy, TwoKilometreFlightDriftsAtMostOnePercent) {
  testing::TempDir tmp("vo2km");
  simulate("odometry-2km.toml", tmp / "ds");
  std::string log;
  const std::string ds = (tmp / "ds").string();
  ASSERT_EQ(sh(kBin + "/skyfix run " + kSrc + "/configs/vo_imu_baro.toml --set data.path=" + ds +
                   " --set odometry.rig=" + ds + "/rig.toml --set odometry.reanchor=false --set odometry_log.path=" +
                   (tmp / "odo.csv").string() + " --set fused_log.path=" + (tmp / "fused.csv").string(),
               log),
            0)
      << log;
  const TrajectoryMetrics m = score(tmp / "ds", tmp / "odo.csv");
  std::printf("odometry over %.0f m: drift %.3f %% (max %.3f %% after 200 m), RPE 100 m %.3f %%, ATE %.2f m\n",
              m.distance_m, m.drift_pct, m.max_drift_pct, m.rpe_mean_pct, m.ate_rmse_m);
  EXPECT_GT(m.distance_m, 1900);
  EXPECT_LE(m.drift_pct, 1.0);
  EXPECT_LE(m.max_drift_pct, 1.0);
  EXPECT_EQ(m.samples, 2160);  // a pose for every frame pair: nothing lost
}

// Real photos: per frame pair, the odometry's displacement against the EXIF GPS displacement.
struct PairError {
  double angle_deg, scale;
};
std::vector<PairError> pair_errors(const std::filesystem::path& delta_csv, const std::filesystem::path& gnss_csv) {
  const CsvTable d = CsvTable::read(delta_csv), g = CsvTable::read(gnss_csv);
  std::map<long long, Eigen::Vector2d> pos;
  int zone = 0;
  for (std::size_t r = 0; r < g.rows(); ++r) {
    const geo::LatLon ll{*g.number(r, g.require_column("lat")), *g.number(r, g.require_column("lon"))};
    if (!zone) zone = geo::to_utm(ll).zone;
    const auto u = geo::to_utm(ll, zone);
    pos[static_cast<long long>(*g.number(r, 0))] = {u.easting_m, u.northing_m};
  }
  std::vector<PairError> out;
  for (std::size_t r = 0; r < d.rows(); ++r) {
    const auto t = static_cast<long long>(*d.number(r, 0));
    auto it = pos.find(t);
    if (*d.number(r, d.require_column("valid")) == 0 || it == pos.end() || it == pos.begin()) continue;
    const Eigen::Vector2d truth = it->second - std::prev(it)->second;
    const Eigen::Vector2d odo(*d.number(r, d.require_column("de_m")), *d.number(r, d.require_column("dn_m")));
    const double a = std::remainder(std::atan2(odo.y(), odo.x()) - std::atan2(truth.y(), truth.x()), 2 * M_PI);
    out.push_back({a * 180 / M_PI, odo.norm() / truth.norm()});
  }
  return out;
}

// A pose log of a real-photo config against its EXIF GPS log.
TrajectoryMetrics against_gps(const testing::TempDir& tmp, const std::string& log) {
  int zone = 0;
  const auto gps = read_trajectory_csv(tmp / "gnss_log.csv", zone);
  return evaluate_trajectory(gps, read_trajectory_csv(tmp / log, zone));
}

std::string run_data_config(const std::string& name, const std::filesystem::path& data, const testing::TempDir& tmp) {
  std::string log, sets = " --set photos.path=" + (data / "images").string();
  for (const char* sink : {"odometry_log", "delta_log", "fused_log", "gnss_log", "naive_log"})
    sets += std::string(" --set ") + sink + ".path=" + (tmp / (std::string(sink) + ".csv")).string();
  EXPECT_EQ(sh(kBin + "/skyfix run " + kSrc + "/configs/data/" + name + "-vo.toml" + sets, log), 0) << log;
  return log;
}

// brighton-beach: 18 DJI photos on three lines. Every pair's displacement is within 6 deg of
// the EXIF GPS one, its length within -10 %/+25 % (median +12 % at most): the intrinsics are
// estimated (5 % apart in the README) and the height is above take-off, not above the ground. The middle line's XMP yaw turns 180 deg
// while the camera does not (docs/results.md): the yaw check corrects it from the images, so
// that line no longer runs backwards.
TEST(OdometryRealData, BrightonBeachEveryLineMatchesGpsDespiteTheXmpYaw) {
  SKYFIX_REQUIRE_DATA(data, "brighton-beach");
  testing::TempDir tmp("vo_brighton");
  const std::string log = run_data_config("brighton-beach", data, tmp);
  EXPECT_EQ(CsvTable::read(tmp / "odometry_log.csv").rows(), 18u);
  EXPECT_EQ(CsvTable::read(tmp / "fused_log.csv").rows(), 18u);
  EXPECT_NE(log.find("2 frame pairs contradicted the attitude's yaw (corrected from the images)"), std::string::npos)
      << log;
  const auto e = pair_errors(tmp / "delta_log.csv", tmp / "gnss_log.csv");
  ASSERT_EQ(e.size(), 17u);
  std::vector<double> scales;
  for (std::size_t i = 0; i < e.size(); ++i) {
    std::printf("pair %zu: direction %+.1f deg, length x%.3f\n", i, e[i].angle_deg, e[i].scale);
    EXPECT_LT(std::abs(e[i].angle_deg), 6.0) << "pair " << i;
    EXPECT_GT(e[i].scale, 0.9) << "pair " << i;
    EXPECT_LT(e[i].scale, 1.25) << "pair " << i;
    scales.push_back(e[i].scale);
  }
  std::nth_element(scales.begin(), scales.begin() + scales.size() / 2, scales.end());
  EXPECT_LT(scales[scales.size() / 2], 1.12);
  // The naive script on the same matches in the same run runs the middle line backwards.
  const TrajectoryMetrics ours = against_gps(tmp, "odometry_log.csv"), naive = against_gps(tmp, "naive_log.csv");
  std::printf("brighton-beach drift: odometry %.1f %%, the naive script %.1f %%\n", ours.drift_pct, naive.drift_pct);
  EXPECT_LT(ours.drift_pct, 10.0);
  EXPECT_LT(ours.drift_pct, naive.drift_pct / 3);
}

// seneca: 60 senseFly NIR frames ~30 m apart (fixed camera, airframe attitude, low texture):
// most pairs match; their directions agree with GPS to a median of 15 deg.
TEST(OdometryRealData, SenecaPairsAgreeWithGpsAndTurnsCoastAlongTheHeading) {
  SKYFIX_REQUIRE_DATA(data, "seneca");
  testing::TempDir tmp("vo_seneca");
  run_data_config("seneca", data, tmp);
  EXPECT_EQ(CsvTable::read(tmp / "odometry_log.csv").rows(), 60u);
  const auto e = pair_errors(tmp / "delta_log.csv", tmp / "gnss_log.csv");
  std::vector<double> a;
  for (const auto& p : e) a.push_back(std::abs(p.angle_deg));
  std::sort(a.begin(), a.end());
  ASSERT_GE(a.size(), 30u) << "fewer than half the 59 pairs matched";
  std::printf("seneca: %zu of 59 pairs, median direction error %.1f deg\n", a.size(), a[a.size() / 2]);
  EXPECT_LT(a[a.size() / 2], 15.0);
  // The failed pairs (the turns) coast along the heading (coast = "heading"), each end at the
  // speed flown on its course (the wind's upwind and downwind legs): per step, nearer the GPS
  // step than the naive script's reuse of the last step, and the whole line drifts less than
  // the naive script's, in the same run.
  const TrajectoryMetrics ours = against_gps(tmp, "odometry_log.csv"), naive = against_gps(tmp, "naive_log.csv");
  ASSERT_EQ(ours.times, naive.times);
  const CsvTable delta = CsvTable::read(tmp / "delta_log.csv");
  std::set<Timestamp> failed;
  for (std::size_t r = 0; r < delta.rows(); ++r)
    if (*delta.number(r, delta.require_column("valid")) == 0)
      failed.insert(static_cast<Timestamp>(*delta.number(r, 0)));
  double ours_err = 0, naive_err = 0;
  int steps = 0;
  for (std::size_t i = 1; i < ours.times.size(); ++i) {
    if (!failed.count(ours.times[i])) continue;
    const Eigen::Vector2d truth = ours.truth_en[i] - ours.truth_en[i - 1];
    ours_err += (ours.estimate_en[i] - ours.estimate_en[i - 1] - truth).norm();
    naive_err += (naive.estimate_en[i] - naive.estimate_en[i - 1] - truth).norm();
    ++steps;
  }
  std::printf("seneca: %d failed pairs, summed step error %.0f m coasting, %.0f m the naive script; drift %.1f %% "
              "(naive %.1f %%)\n",
              steps, ours_err, naive_err, ours.drift_pct, naive.drift_pct);
  EXPECT_GE(steps, 10);
  EXPECT_LT(ours_err, 0.5 * naive_err) << "706 m against 1283 m when the coast took the last speed";
  EXPECT_LT(ours.drift_pct, naive.drift_pct) << "24.2 % against 22.5 % when the coast took the last speed";
}

// GNSS-denied over a real map of another year: the simulator flies over the naip-nd
// 2018 raster, GNSS lost after 60 s (configs/sim/naip-nd.toml); visual GPS at 1 Hz against
// the 2016 raster, with NAIP's absolute error (6 m at 95%) as map_sigma_m = 2.5 m. The two
// years disagree by metres, so genuine GNSS before the outage must not be flagged, and the
// altitude comes from the barometer and visual GPS's scale. No ground height is given (the
// ground there is 560 m above the ellipsoid): the fusion learns it while GNSS is good, and the
// altitude stays inside its own 3 sigma (it slid 63 m low at a stated 2.4 m when the config's
// 400 m was taken as the ground). A wrong stated ground is flagged and not used.
TEST(FusionData, NaipDeniedFlightOnAnotherYearsMap) {
  SKYFIX_REQUIRE_DATA(naip, "naip-nd");
  testing::TempDir tmp("fusion_naip");
  std::string log;
  const std::string ds = (tmp / "ds").string();
  ASSERT_EQ(sh(kBin + "/skyfix simulate -q " + kSrc + "/configs/sim/naip-nd.toml --set output.path=" + ds +
                   " --set map.path=" + (naip / "m_4709963_se_14_1_20180716.tif").string(),
               log),
            0)
      << log;
  ASSERT_EQ(sh(kBin + "/skyfix run " + kSrc + "/configs/vgps_vo_fusion.toml --set data.path=" + ds +
                   " --set odometry.rig=" + ds + "/rig.toml --set vgps_frames.every=2 --set map.path=" +
                   (naip / "m_4709963_se_14_1_20160816.tif").string() +
                   " --set map.map_sigma_m=2.5 --set vgps_log.path=" +
                   (tmp / "vgps.csv").string() + " --set odometry_log.path=" + (tmp / "odo.csv").string() +
                   " --set fused_log.path=" + (tmp / "fused.csv").string(),
               log),
            0)
      << log;
  const TrajectoryMetrics f = score(tmp / "ds", tmp / "fused.csv");
  const CsvTable vgps = CsvTable::read(tmp / "vgps.csv");
  const int status = vgps.require_column("status");
  int fixes = 0;
  for (std::size_t r = 0; r < vgps.rows(); ++r) fixes += vgps.cell(r, status) == "ok";
  std::printf("visual GPS %d of %zu frames (%.1f %%); fused ATE %.2f m, p95 %.2f m, max %.2f m, altitude RMSE %.2f m\n",
              fixes, vgps.rows(), 100.0 * fixes / std::max<std::size_t>(1, vgps.rows()), f.ate_rmse_m, f.p95_m,
              f.max_m, f.vertical_rmse_m);
  std::printf("altitude within its 3-sigma at %.1f %% of poses\n", 100 * f.vertical_within_3sigma);
  EXPECT_GT(f.distance_m, 6000);
  EXPECT_LT(f.vertical_rmse_m, 5.0);
  EXPECT_GE(f.vertical_within_3sigma, 0.99) << "the altitude inside its own 3-sigma";
  EXPECT_GE(fixes, 0.7 * vgps.rows());
  // Within the map's own error: NAIP is 6 m at 95%.
  EXPECT_LT(f.ate_rmse_m, 6.0);
  EXPECT_LT(f.max_m, 15.0);
  EXPECT_EQ(log.find("GNSS flagged"), std::string::npos) << log;
  const CsvTable fused = CsvTable::read(tmp / "fused.csv");
  const int reason = fused.require_column("reason");
  for (std::size_t r = 0; r < fused.rows(); ++r)
    EXPECT_EQ(fused.cell(r, reason).find("GNSS flagged"), std::string::npos) << "row " << r;
}

}  // namespace
}  // namespace skyfix
