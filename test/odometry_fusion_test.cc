// The shipped odometry and fusion pipelines on simulated flights, run as users run them, and
// scored against the simulator's ground truth (issue 5's acceptance).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <map>

#include "skyfix/core/geo/geodesy.h"
#include "skyfix/estimators/evaluation/trajectory.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/test/kit/data.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

int sh(const std::string& cmd, std::string& output) {
  const testing::ShellResult r = testing::run_shell(cmd);
  output += r.output;
  return r.code;
}

const std::string kBin = SKYFIX_BIN_DIR;
const std::string kSrc = SKYFIX_SOURCE_DIR;

void simulate(const std::string& config, const std::filesystem::path& out) {
  std::string log;
  ASSERT_EQ(sh(kBin + "/skyfix simulate -q " + kSrc + "/configs/sim/" + config + " --set output.path=" + out.string(), log),
            0)
      << log;
}

TrajectoryMetrics score(const std::filesystem::path& dataset, const std::filesystem::path& estimate) {
  int zone = 0;
  const auto truth = read_trajectory_csv(dataset / "truth.csv", zone);
  return evaluate_trajectory(truth, read_trajectory_csv(estimate, zone));
}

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

// 10.9 km, GNSS lost at t = 60 s for 5 minutes and back with a 200 m spoofing offset to the end;
// odometry on every frame, visual GPS at 2 Hz, GNSS checked against visual GPS.
TEST(FusionAccuracy, TenKilometresBoundedThroughOutageAndSpoofing) {
  testing::TempDir tmp("fusion10km");
  simulate("long-flight.toml", tmp / "ds");
  std::string log;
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
  double worst = 0, worst_after_spoof = 0;
  std::vector<double> first, last;
  for (std::size_t i = 0; i < f.times.size(); ++i) {
    const double t = f.times[i] * 1e-9, d = f.distances_m[i];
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
    if (*fused.number(r, ts) > 361e9) {
      ++after;
      flagged += fused.cell(r, reason).find("GNSS flagged") != std::string::npos;
    }
  EXPECT_EQ(flagged, after) << "GNSS stays flagged while it is spoofed";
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

std::string run_data_config(const std::string& name, const std::filesystem::path& data, const testing::TempDir& tmp) {
  std::string log, sets = " --set photos.path=" + (data / "images").string();
  for (const char* sink : {"odometry_log", "delta_log", "fused_log", "gnss_log"})
    sets += std::string(" --set ") + sink + ".path=" + (tmp / (std::string(sink) + ".csv")).string();
  EXPECT_EQ(sh(kBin + "/skyfix run " + kSrc + "/configs/data/" + name + "-vo.toml" + sets, log), 0) << log;
  return log;
}

// brighton-beach: 18 DJI photos on three lines. The first line (five pairs, heading 45 deg)
// gives displacements within 5 deg and 20 % of the EXIF GPS ones, with estimated intrinsics.
TEST(OdometryRealData, BrightonBeachFirstLineMatchesGps) {
  SKYFIX_REQUIRE_DATA(data, "brighton-beach");
  testing::TempDir tmp("vo_brighton");
  run_data_config("brighton-beach", data, tmp);
  EXPECT_EQ(CsvTable::read(tmp / "odometry_log.csv").rows(), 18u);
  EXPECT_EQ(CsvTable::read(tmp / "fused_log.csv").rows(), 18u);
  const auto e = pair_errors(tmp / "delta_log.csv", tmp / "gnss_log.csv");
  ASSERT_GE(e.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    std::printf("pair %d: direction %+.1f deg, length x%.3f\n", i, e[i].angle_deg, e[i].scale);
    EXPECT_LT(std::abs(e[i].angle_deg), 5.0);
    EXPECT_GT(e[i].scale, 0.9);
    EXPECT_LT(e[i].scale, 1.2);
  }
}

// seneca: 60 senseFly NIR frames ~30 m apart (fixed camera, airframe attitude, low texture):
// most pairs match; their directions agree with GPS to a median of 15 deg.
TEST(OdometryRealData, SenecaPairsAgreeWithGpsInDirection) {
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
}

}  // namespace
}  // namespace skyfix
