// The swarm paper's formation law: eq. 3 (the slot behind the leader) and eq. 4 (the speed).
#include <gtest/gtest.h>

#include <cmath>

#include "skyfix/estimators/swarm/formation.h"

namespace skyfix {
namespace {

TEST(Formation, Eq3PutsTheFollowerDBehindTheLeaderAlongItsHeading) {
  FormationOptions o;
  o.distance_m = 15;
  for (const double psi : {0.0, 30.0, 90.0, 225.0}) {
    LeaderState l;
    l.en = {100, 200};
    l.heading_deg = psi;
    const FollowerCommand c = follow(l, {0, 0}, o);
    const double r = psi * M_PI / 180;
    EXPECT_NEAR(c.target.x(), 100 - 15 * std::sin(r), 1e-12) << psi;  // X_L - D sin(psi)
    EXPECT_NEAR(c.target.y(), 200 - 15 * std::cos(r), 1e-12) << psi;  // Y_L - D cos(psi)
  }
}

TEST(Formation, Eq4SpeedsUpByGainTimesTheLagAndSteersOntoTheTrack) {
  FormationOptions o;  // k = 0.1, D = 15
  LeaderState l;
  l.en = {0, 0};
  l.heading_deg = 0;  // north
  l.velocity = {0, 1.5};
  // 5 m behind the slot (20 m behind the leader), on the track: V = 1.5 + 0.1 * 5.
  FollowerCommand c = follow(l, {0, -20}, o);
  EXPECT_NEAR(c.along_error_m, 5, 1e-12);
  EXPECT_NEAR(c.velocity.y(), 2.0, 1e-12);
  EXPECT_NEAR(c.velocity.x(), 0, 1e-12);
  EXPECT_NEAR(c.separation_m, 20, 1e-12);
  // Ahead of the slot: slower than the leader. 2 m east of the track: pulled west by 0.2 m/s.
  c = follow(l, {2, -12}, o);
  EXPECT_NEAR(c.velocity.y(), 1.5 - 0.3, 1e-12);
  EXPECT_NEAR(c.velocity.x(), -0.2, 1e-12);
  // The speed limit keeps the direction.
  o.max_speed_mps = 3;
  c = follow(l, {0, -200}, o);
  EXPECT_NEAR(c.velocity.norm(), 3, 1e-12);
  EXPECT_NEAR(c.velocity.x(), 0, 1e-12);
}

TEST(Formation, LineAndVSlotsForSeveralFollowers) {
  FormationOptions o;
  o.distance_m = 10;
  for (int i = 1; i <= 3; ++i) {
    o.index = i;
    const Eigen::Vector2d s = formation_offset(o, 90);  // leader flying east
    EXPECT_NEAR(s.x(), -10.0 * i, 1e-9);
    EXPECT_NEAR(s.y(), 0, 1e-9);
  }
  o.shape = "v";
  o.v_angle_deg = 30;
  o.index = 1;  // left arm of a north-bound leader: south-west
  Eigen::Vector2d s = formation_offset(o, 0);
  EXPECT_NEAR(s.x(), -10 * std::sin(M_PI / 6), 1e-9);
  EXPECT_NEAR(s.y(), -10 * std::cos(M_PI / 6), 1e-9);
  o.index = 2;  // right arm: south-east, same rank
  s = formation_offset(o, 0);
  EXPECT_NEAR(s.x(), 10 * std::sin(M_PI / 6), 1e-9);
  EXPECT_NEAR(s.y(), -10 * std::cos(M_PI / 6), 1e-9);
  o.index = 3;  // rank 2 on the left
  EXPECT_NEAR(formation_offset(o, 0).norm(), 20, 1e-9);
  // Neighbouring slots are D apart or more: no two followers share a place.
  for (int i = 1; i <= 5; ++i)
    for (int j = i + 1; j <= 5; ++j) {
      FormationOptions a = o, b = o;
      a.index = i, b.index = j;
      EXPECT_GE((formation_offset(a, 45) - formation_offset(b, 45)).norm(), 10 * 2 * std::sin(M_PI / 6) - 1e-9);
    }
}

msg::PoseEstimate own(double e, double n) {
  msg::PoseEstimate p;
  p.status = msg::FixStatus::kOk;
  p.east_m = e, p.north_m = n, p.alt_m = 50, p.utm_zone = 33, p.heading_deg = 10;
  return p;
}

msg::AgentState leader_at(double e, double n) {
  msg::AgentState l;
  l.status = msg::FixStatus::kOk;
  l.east_m = e, l.north_m = n, l.alt_m = 60, l.utm_zone = 33, l.heading_deg = 0;
  l.velocity_enu = Eigen::Vector3d(0, 5, 1);
  return l;
}

TEST(FollowerPolicy, FollowsTheSlotBehindTheLeaderCarriedForwardToItsTime) {
  FollowerOptions o;
  o.distance_m = 10;
  o.altitude_offset_m = -2;
  FollowerPolicy f(o);
  const msg::AgentState l = leader_at(0, 100);
  const FollowerPolicy::Step s = f.step(own(0, 80), &l, 0.5);
  EXPECT_EQ(s.setpoint.mode, "follow");
  EXPECT_EQ(s.change, FollowerPolicy::Change::kNone);  // the first mode is not a change
  EXPECT_NEAR(s.setpoint.east_m, 0, 1e-9);
  EXPECT_NEAR(s.setpoint.north_m, 100 + 5 * 0.5 - 10, 1e-9);  // X_L + V_L age - D
  EXPECT_NEAR(s.setpoint.up_m, 60 + 1 * 0.5 - 2, 1e-9);
  EXPECT_EQ(s.setpoint.utm_zone, 33);
}

TEST(FollowerPolicy, HoldsWhereItLastKnewItselfAndSaysWhyOncePerKind) {
  FollowerOptions o;
  o.link_timeout_s = 1.0;
  FollowerPolicy f(o);
  msg::AgentState l = leader_at(0, 100);
  EXPECT_EQ(f.step(own(0, 80), &l, 0.1).setpoint.mode, "follow");
  FollowerPolicy::Step s = f.step(own(1, 81), &l, 2.5);  // stale leader
  EXPECT_EQ(s.setpoint.mode, "hold");
  EXPECT_EQ(s.change, FollowerPolicy::Change::kHolding);
  EXPECT_EQ(s.setpoint.reason, "no leader state for 2.5 s (link_timeout_s 1.0 s)");
  EXPECT_EQ(s.setpoint.velocity_enu, Eigen::Vector3d::Zero());
  EXPECT_NEAR(s.setpoint.north_m, 81, 1e-9);
  s = f.step(own(1, 81), &l, 3.5);  // the same kind of hold, older: no new change
  EXPECT_EQ(s.change, FollowerPolicy::Change::kNone);
  msg::PoseEstimate lost = own(5, 90);
  lost.status = msg::FixStatus::kLost;
  s = f.step(lost, &l, 0.1);  // own fix lost: holds at the last good own pose
  EXPECT_EQ(s.change, FollowerPolicy::Change::kHolding);
  EXPECT_EQ(s.setpoint.reason.rfind("own position: ", 0), 0u) << s.setpoint.reason;
  EXPECT_NEAR(s.setpoint.north_m, 81, 1e-9);
  l.utm_zone = 34;
  EXPECT_NE(f.step(own(1, 81), &l, 0.1).setpoint.reason.find("another frame (UTM zone 34, ours 33)"), std::string::npos);
  l.utm_zone = 33;
  EXPECT_EQ(f.step(own(1, 81), &l, 0.1).change, FollowerPolicy::Change::kFollowingAgain);
  EXPECT_EQ(f.step(own(1, 81), nullptr, INFINITY).setpoint.reason, "no leader state yet");
}

}  // namespace
}  // namespace skyfix
