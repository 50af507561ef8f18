// Trajectory metrics on trajectories with known errors.
#include <gtest/gtest.h>

#include <fstream>

#include "skyfix/core/geo/geodesy.h"
#include "skyfix/estimators/evaluation/trajectory.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

constexpr Timestamp kSec = 1000000000;

std::vector<TrajectorySample> straight_east(int n, double speed = 10) {
  std::vector<TrajectorySample> v;
  for (int i = 0; i < n; ++i) v.push_back({i * kSec, {500000 + speed * i, 5200000, 100}});
  return v;
}

TEST(TrajectoryEval, ConstantOffsetHasNoDriftAndItsAte) {
  const auto truth = straight_east(101);
  auto est = truth;
  for (auto& s : est) s.p += Eigen::Vector3d(3, 4, 1);
  const TrajectoryMetrics m = evaluate_trajectory(truth, est);
  EXPECT_EQ(m.samples, 101);
  EXPECT_NEAR(m.ate_rmse_m, 5, 1e-9);
  EXPECT_NEAR(m.vertical_rmse_m, 1, 1e-9);
  EXPECT_NEAR(m.drift_pct, 0, 1e-9);
  EXPECT_NEAR(m.rpe_rmse_m, 0, 1e-9);
  EXPECT_NEAR(m.distance_m, 1000, 1e-9);
  EXPECT_NEAR(m.p50_m, 5, 1e-9);
}

TEST(TrajectoryEval, LinearDriftIsItsPercentageOfDistance) {
  const auto truth = straight_east(201);  // 2 km
  auto est = truth;
  for (std::size_t i = 0; i < est.size(); ++i) est[i].p.y() += 0.01 * 10 * i;  // 1 % cross-track
  const TrajectoryMetrics m = evaluate_trajectory(truth, est, 100);
  EXPECT_NEAR(m.drift_pct, 1.0, 1e-9);
  EXPECT_NEAR(m.max_drift_pct, 1.0, 1e-9);
  EXPECT_NEAR(m.final_error_m, 20, 1e-9);
  EXPECT_NEAR(m.rpe_mean_pct, 1.0, 1e-9);
  EXPECT_NEAR(m.rpe_rmse_m, 1.0, 1e-9);
}

TEST(TrajectoryEval, TruthIsInterpolatedAndOutsideSamplesSkipped) {
  const auto truth = straight_east(11);
  std::vector<TrajectorySample> est{{kSec / 2, {500005, 5200000, 100}}, {20 * kSec, {0, 0, 0}}};
  const TrajectoryMetrics m = evaluate_trajectory(truth, est);
  EXPECT_EQ(m.samples, 1);
  EXPECT_EQ(m.skipped, 1);
  EXPECT_NEAR(m.max_m, 0, 1e-9);
}

TEST(TrajectoryEval, ReadsPoseCsvsSkippingRowsThatAreNotOk) {
  testing::TempDir tmp("traj");
  std::ofstream f(tmp / "est.csv");
  f << "timestamp_ns,image,status,lat,lon,alt_m\n"
    << "0,,ok,47.0,9.0,500\n"
    << "1000000000,,rejected,,,\n"
    << "2000000000,,ok,47.001,9.0,501\n";
  f.close();
  int zone = 0;
  const auto v = read_trajectory_csv(tmp / "est.csv", zone);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(zone, 32);
  EXPECT_NEAR(v[1].p.y() - v[0].p.y(), 111.2, 0.5);
  EXPECT_NEAR(v[1].p.z(), 501, 1e-9);
  const cv::Mat png = plot_trajectory(evaluate_trajectory(v, v));
  EXPECT_FALSE(png.empty());
}

}  // namespace
}  // namespace skyfix
