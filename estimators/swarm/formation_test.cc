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

}  // namespace
}  // namespace skyfix
