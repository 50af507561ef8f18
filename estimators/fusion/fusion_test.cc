// The fusion filter: gates, heading-bias estimation, GNSS spoofing flagged against visual
// GPS, late fixes replayed, outages.
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "skyfix/estimators/fusion/fusion_filter.h"

namespace skyfix {
namespace {

constexpr Timestamp kSec = 1000000000;

// A vehicle flying east at 10 m/s at 100 m, turning north over t = 60..70 s (9 deg/s, 1.6 m/s^2),
// then flying north; odometry at 10 Hz
// rotated by `bias_deg` (the attitude source's heading error), GNSS at 5 Hz, visual GPS at 1 Hz.
struct Scenario {
  double bias_deg = 0;
  double odo_sigma = 0.02;  // per frame, m
  double gnss_sigma = 1.5, vgps_sigma = 1.0;
  std::function<bool(double)> gnss_on = [](double) { return true; };
  std::function<Eigen::Vector2d(double)> spoof = [](double) { return Eigen::Vector2d(0, 0); };
  bool vgps = false;
  double duration_s = 120;

  static constexpr double kRadius = 10 / (M_PI / 20);
  static Eigen::Vector3d truth(double t) {
    const Eigen::Vector3d origin(500000, 5200000, 100);
    if (t <= 60) return origin + Eigen::Vector3d(10 * t, 0, 0);
    if (t <= 70) {
      const double a = (t - 60) * M_PI / 20;
      return origin + Eigen::Vector3d(600 + kRadius * std::sin(a), kRadius * (1 - std::cos(a)), 0);
    }
    return origin + Eigen::Vector3d(600 + kRadius, kRadius + 10 * (t - 70), 0);
  }
  static double heading_deg(double t) { return t <= 60 ? 90 : t <= 70 ? 90 - (t - 60) * 9 : 0; }

  // Runs the filter; returns the maximum horizontal error after the first 10 s.
  double run(FusionFilter& f, std::mt19937& rng) const {
    std::normal_distribution<double> n(0, 1);
    const double b = bias_deg * M_PI / 180;
    Eigen::Matrix2d R;
    R << std::cos(b), -std::sin(b), std::sin(b), std::cos(b);
    double worst = 0;
    for (int k = 0; k <= duration_s * 10; ++k) {
      const double t = k * 0.1;
      const Timestamp ts = static_cast<Timestamp>(k) * kSec / 10;
      if (k % 2 == 0 && gnss_on(t)) {
        PositionFix g;
        g.enu = truth(t) + Eigen::Vector3d(n(rng), n(rng), n(rng)) * gnss_sigma;
        g.enu.head<2>() += spoof(t);
        g.covariance = Eigen::Matrix3d::Identity() * gnss_sigma * gnss_sigma;
        f.add_fix(ts, FusionFilter::Source::kGnss, g);
      }
      if (vgps && k % 10 == 5) {
        PositionFix v;
        v.enu = truth(t) + Eigen::Vector3d(n(rng), n(rng), 0) * vgps_sigma;
        v.covariance = Eigen::Matrix3d::Identity() * vgps_sigma * vgps_sigma;
        v.has_height = false;
        f.add_fix(ts, FusionFilter::Source::kVgps, v);
      }
      if (k > 0) {
        msg::Displacement d;
        d.valid = true;
        d.dt_s = 0.1;
        const Eigen::Vector3d step = truth(t) - truth(t - 0.1);
        d.delta_enu << R * step.head<2>() + Eigen::Vector2d(n(rng), n(rng)) * odo_sigma, step.z();
        d.covariance = Eigen::Matrix3d::Identity() * odo_sigma * odo_sigma;
        d.heading_deg = heading_deg(t) - bias_deg;  // attitude heading carries the bias
        f.add_odometry(ts, d);
        if (t > 10 && f.initialized()) worst = std::max(worst, (f.position() - truth(t)).head<2>().norm());
      }
    }
    return worst;
  }
};

TEST(FusionFilter, ChiSquareQuantilesMatchTables) {
  EXPECT_NEAR(FusionFilter::chi2_quantile(0.95, 1), 3.841, 1e-3);
  EXPECT_NEAR(FusionFilter::chi2_quantile(0.99, 2), 9.210, 1e-3);
  EXPECT_NEAR(FusionFilter::chi2_quantile(0.999, 3), 16.266, 1e-3);
}

TEST(FusionFilter, OdometryAndGnssTrackTheTruth) {
  FusionFilter f{FusionOptions{}};
  std::mt19937 rng(1);
  const double worst = Scenario{}.run(f, rng);
  EXPECT_LT(worst, 2.0);
  EXPECT_EQ(f.counts().gnss_rejected, 0);
  EXPECT_LT(f.counts().odometry_rejected, 5);
  EXPECT_NEAR(f.velocity().y(), 10, 0.6);  // flying north (one frame of odometry noise: 0.28 m/s)
}

TEST(FusionFilter, EstimatesTheAttitudeHeadingBiasFromFixes) {
  Scenario s;
  s.bias_deg = 3;
  FusionFilter f{FusionOptions{}};
  std::mt19937 rng(2);
  s.run(f, rng);
  EXPECT_NEAR(f.heading_bias_rad() * 180 / M_PI, 3, 0.3);  // odometry turned 3 deg anticlockwise
  EXPECT_NEAR(f.heading_rad(), M_PI / 2, 0.01);              // flying north (ENU yaw 90 deg)
}

TEST(FusionFilter, GnssOutageIsBridgedByOdometry) {
  Scenario s;
  s.gnss_on = [](double t) { return t < 30 || t > 100; };
  FusionFilter f{FusionOptions{}};
  std::mt19937 rng(3);
  EXPECT_LT(s.run(f, rng), 5.0);  // 70 s of odometry only, through a turn
}

TEST(FusionFilter, SpoofedGnssIsFlaggedAgainstVisualGpsAndDroppedUntilItAgrees) {
  Scenario s;
  s.vgps = true;
  s.spoof = [](double t) { return t > 40 && t < 80 ? Eigen::Vector2d(200, 0) : Eigen::Vector2d(0, 0); };
  FusionFilter f{FusionOptions{}};
  std::mt19937 rng(4);
  const double worst = s.run(f, rng);
  EXPECT_LT(worst, 3.0);
  EXPECT_EQ(f.counts().gnss_flag_events, 1);
  EXPECT_GE(f.counts().gnss_dropped_flagged, 190);  // ~200 spoofed fixes at 5 Hz
  EXPECT_FALSE(f.gnss_flagged());                   // agrees again after the spoof
  EXPECT_EQ(f.counts().vgps_rejected, 0);
}

TEST(FusionFilter, AnOutlierFixFailsTheGateAndIsCounted) {
  Scenario clean, s;
  s.spoof = [](double t) { return std::abs(t - 50) < 0.05 ? Eigen::Vector2d(0, 60) : Eigen::Vector2d(0, 0); };
  FusionFilter f0{FusionOptions{}}, f{FusionOptions{}};
  std::mt19937 rng0(5), rng(5);
  clean.run(f0, rng0);
  EXPECT_LT(s.run(f, rng), 2.0);
  EXPECT_EQ(f.counts().gnss_rejected, f0.counts().gnss_rejected + 1);  // the same noise, one outlier more
  EXPECT_EQ(f.counts().gnss_flag_events, 0);  // no visual GPS: nothing to flag against
}

// A filter started on a wrong visual GPS fix (60 m off) is locked out: every good fix after it
// fails the gate, and GNSS is even flagged. GNSS and visual GPS agree with each other, so the
// filter re-initializes on them, says so, and GNSS is no longer flagged.
TEST(FusionFilter, ReinitializesWhenGnssAndVisualGpsAgreeAndTheFilterDoesNot) {
  FusionOptions o;  // a confident motion model, as odometry makes it: the gate does not open by itself
  o.accel_psd = 1e-4;
  o.initial_speed_sigma_mps = 0.05;
  FusionFilter f(o);
  const Eigen::Vector3d truth(500000, 5200000, 120);
  auto fix = [&](const Eigen::Vector3d& p, double sigma, bool height) {
    PositionFix x;
    x.enu = p;
    x.covariance = Eigen::Matrix3d::Identity() * sigma * sigma;
    x.has_height = height;
    return x;
  };
  f.add_fix(0, FusionFilter::Source::kVgps, fix(truth + Eigen::Vector3d(60, 0, 0), 1.0, false));
  for (int k = 1; k <= 20; ++k) {
    const Timestamp t = k * kSec / 5;
    f.add_fix(t, FusionFilter::Source::kGnss, fix(truth, 1.5, true));
    if (k % 5 == 0) f.add_fix(t + 1, FusionFilter::Source::kVgps, fix(truth, 1.0, false));
  }
  EXPECT_EQ(f.counts().reinitializations, 1);
  EXPECT_FALSE(f.gnss_flagged());
  EXPECT_LT((f.position() - truth).head<2>().norm(), 3.0);
  EXPECT_LT(std::abs(f.position().z() - truth.z()), 5.0) << "height from GNSS after the restart";
}

TEST(FusionFilter, VisualGpsAltitudeFromScaleSetsTheHeight) {
  FusionFilter f{FusionOptions{}};
  PositionFix v;
  v.enu = Eigen::Vector3d(500000, 5200000, 0);
  v.covariance = Eigen::Matrix3d::Identity();
  v.has_height = false;
  f.add_fix(0, FusionFilter::Source::kVgps, v);
  EXPECT_GT(f.position_covariance()(2, 2), 1e3) << "no height yet";
  v.has_height = true;
  v.enu.z() = 2060;
  v.covariance(2, 2) = 30 * 30;
  for (int k = 1; k <= 10; ++k) f.add_fix(k * kSec, FusionFilter::Source::kVgps, v);
  EXPECT_NEAR(f.position().z(), 2060, 15);
  EXPECT_EQ(f.counts().vgps_height, 10);
}

// Level flight east at 10 m/s, 1500 m above ground that is 560 m above the ellipsoid; GNSS
// (3D, sigma 1.5 / 3 m, its height off by a constant 2 m: a correlated error) for the first
// 10 s, then none; visual GPS at 2 Hz with a height above ground from scale (3%) and, when
// `stated` is finite, a configured ground of that height (sigma 10 m); odometry at 10 Hz with
// the barometer's climb. Returns the worst |height error| / sigma after the outage.
double fly_over_ground(FusionFilter& f, double stated, std::mt19937& rng, double duration_s = 120) {
  std::normal_distribution<double> n(0, 1);
  const Eigen::Vector3d start(500000, 5200000, 2060);
  auto truth = [&](double t) -> Eigen::Vector3d { return start + Eigen::Vector3d(10 * t, 0, 0); };
  double worst = 0;
  for (int k = 0; k <= duration_s * 10; ++k) {
    const double t = k * 0.1;
    const Timestamp ts = static_cast<Timestamp>(k) * kSec / 10;
    if (k % 2 == 0 && t < 10) {
      PositionFix g;
      g.enu = truth(t) + Eigen::Vector3d(1.5 * n(rng), 1.5 * n(rng), 2 + 1 * n(rng));
      g.covariance = Eigen::Vector3d(2.25, 2.25, 9).asDiagonal();
      f.add_fix(ts, FusionFilter::Source::kGnss, g);
    }
    if (k % 5 == 2) {
      PositionFix v;
      v.enu = truth(t) + Eigen::Vector3d(n(rng), n(rng), 0);
      v.covariance = Eigen::Matrix3d::Identity();
      v.has_height = false;
      v.agl_m = 1500 * (1 + 0.03 * n(rng));
      v.agl_var = std::pow(0.03 * 1500, 2);
      if (std::isfinite(stated)) {
        v.ground_m = stated;
        v.ground_var = 100;
        v.ground_stated = true;
      }
      f.add_fix(ts, FusionFilter::Source::kVgps, v);
    }
    if (k > 0) {
      msg::Displacement d;
      d.valid = true;
      d.dt_s = 0.1;
      d.delta_enu << 1 + 0.02 * n(rng), 0.02 * n(rng), 0.05 * n(rng);
      d.covariance = Eigen::Vector3d(4e-4, 4e-4, 0.09).asDiagonal();
      f.add_odometry(ts, d);
      if (t > 10)
        worst = std::max(worst, std::abs(f.position().z() - truth(t).z()) / std::sqrt(f.position_covariance()(2, 2)));
    }
  }
  return worst;
}

TEST(FusionFilter, TheGroundIsLearnedWhileGnssIsGoodAndCarriedThroughTheOutage) {
  FusionFilter f{FusionOptions{}};
  std::mt19937 rng(11);
  const double worst = fly_over_ground(f, NAN, rng);
  ASSERT_TRUE(f.ground_known());
  EXPECT_NEAR(f.ground_height(), 560, 3 * std::sqrt(f.ground_variance()));
  EXPECT_LT(std::sqrt(f.ground_variance()), 60);
  EXPECT_NEAR(f.position().z(), 2060, 10);
  EXPECT_LT(worst, 3.0) << "the height's stated sigma is honest";
  EXPECT_GT(f.counts().vgps_agl, 200);
  EXPECT_FALSE(f.ground_flagged());
}

TEST(FusionFilter, AStatedGroundThatContradictsGnssIsFlaggedAndNotUsed) {
  FusionFilter f{FusionOptions{}};
  std::mt19937 rng(12);
  const double worst = fly_over_ground(f, 400, rng);  // the config says 400; the ground is 560
  EXPECT_TRUE(f.ground_flagged());
  EXPECT_NEAR(f.ground_flag_m(), 400 - 560, 40);
  EXPECT_EQ(f.counts().stated_ground_flagged, 1);
  EXPECT_NEAR(f.position().z(), 2060, 10) << "the height does not slide to the stated ground";
  EXPECT_LT(worst, 3.0);
  // The right stated ground is not flagged.
  FusionFilter g{FusionOptions{}};
  std::mt19937 rng2(12);
  fly_over_ground(g, 562, rng2);
  EXPECT_FALSE(g.ground_flagged());
}

// A re-initialization (GNSS and visual GPS agree with each other, not with the filter) starts
// the position again; the ground under the vehicle is the terrain's and is kept.
TEST(FusionFilter, AReinitializationKeepsTheLearnedGround) {
  FusionFilter f{FusionOptions{}};
  std::mt19937 rng(14);
  fly_over_ground(f, NAN, rng, 30);
  ASSERT_TRUE(f.ground_known());
  const double g = f.ground_height(), gv = f.ground_variance();
  const Eigen::Vector3d off = f.position() + Eigen::Vector3d(400, 0, 0);
  for (int k = 1; k <= 4; ++k) {
    const Timestamp t = 30 * kSec + k * kSec / 5;
    PositionFix v;
    v.enu = off;
    v.covariance = Eigen::Matrix3d::Identity();
    v.has_height = false;
    f.add_fix(t, FusionFilter::Source::kVgps, v);
    PositionFix n = v;
    n.has_height = true;
    n.covariance = Eigen::Vector3d(2.25, 2.25, 9).asDiagonal();
    f.add_fix(t + 1000, FusionFilter::Source::kGnss, n);
  }
  ASSERT_GE(f.counts().reinitializations, 1);
  EXPECT_TRUE(f.ground_known());
  EXPECT_NEAR(f.ground_height(), g, 0.5);          // kept, not started again from nothing
  EXPECT_LT(f.ground_variance(), 1.5 * gv);         // grown only by the ground's random walk since
}

TEST(FusionFilter, GnssHeightsAveragedAreNoBetterThanOneFix) {
  FusionFilter f{FusionOptions{}};
  std::mt19937 rng(13);
  fly_over_ground(f, NAN, rng, 9.9);  // GNSS throughout
  EXPECT_GE(std::sqrt(f.position_covariance()(2, 2)), 3.0 - 1e-6);
  FusionOptions o;
  o.gnss_vertical_floor = false;
  FusionFilter g{o};
  std::mt19937 rng2(13);
  fly_over_ground(g, NAN, rng2, 9.9);
  EXPECT_LT(std::sqrt(g.position_covariance()(2, 2)), 1.5);
}

TEST(FusionFilter, LateFixInsideTheWindowGivesTheInOrderResult) {
  FusionOptions o;
  FusionFilter in_order(o), late(o);
  PositionFix fix;
  fix.enu = {0, 0, 100};
  fix.covariance = Eigen::Matrix3d::Identity();
  in_order.add_fix(0, FusionFilter::Source::kGnss, fix);
  late.add_fix(0, FusionFilter::Source::kGnss, fix);
  msg::Displacement d;
  d.valid = true;
  d.dt_s = 0.1;
  d.delta_enu = {1, 0, 0};
  d.covariance = Eigen::Matrix3d::Identity() * 1e-4;
  d.heading_deg = 90;
  PositionFix mid;
  mid.enu = {5.3, 0.4, 100};
  mid.covariance = Eigen::Matrix3d::Identity() * 0.25;
  for (int k = 1; k <= 10; ++k) {
    const Timestamp t = k * kSec / 10;
    in_order.add_odometry(t, d);
    if (k == 5) in_order.add_fix(t + 1, FusionFilter::Source::kGnss, mid);
    late.add_odometry(t, d);
  }
  late.add_fix(5 * kSec / 10 + 1, FusionFilter::Source::kGnss, mid);  // arrives 0.5 s late
  EXPECT_EQ(late.counts().late_replayed, 1);
  EXPECT_LT((late.position() - in_order.position()).norm(), 1e-9);
  EXPECT_LT((late.position_covariance() - in_order.position_covariance()).norm(), 1e-9);

  late.add_fix(kSec / 10 - 5 * kSec, FusionFilter::Source::kGnss, mid);  // 5 s late: beyond the window
  EXPECT_EQ(late.counts().late_dropped, 1);
}

}  // namespace
}  // namespace skyfix
