#include "skyfix/estimators/evaluation/formation.h"

#include <gtest/gtest.h>

#include <cmath>

namespace skyfix {
namespace {

constexpr Timestamp kSec = 1'000'000'000;

// A leader flying north at 2 m/s; a follower exactly D behind it, and its own estimate 1 m
// east of its truth with a tilt 0.3 degrees off in pitch and 0.4 in roll.
TEST(FormationReport, DistanceSlotOwnFixAndTiltErrorsAgainstTheTruth) {
  AgentTracks leader, follower;
  leader.name = "leader", follower.name = "f1";
  follower.slot.distance_m = 15;
  for (int k = 0; k <= 20; ++k) {
    AgentSample l;
    l.t = k * kSec;
    l.en = Eigen::Vector2d(100, 200 + 2.0 * k);
    l.heading_deg = 0, l.pitch_deg = -2, l.roll_deg = 1;
    leader.truth.push_back(l);
    AgentSample f = l;
    f.en.y() -= 15;
    follower.truth.push_back(f);
    if (k % 2 == 0) {  // estimates at half the rate, between which the truth is interpolated
      AgentSample e = f;
      e.t += kSec / 2;
      e.en += Eigen::Vector2d(1, 1.0);  // the truth moved 1 m north in the half second
      e.pitch_deg = -2 + 0.3, e.roll_deg = 1 - 0.4;
      follower.estimate.push_back(e);
    }
  }
  leader.estimate = leader.truth;
  const FormationReport r = evaluate_formation(leader, {follower});
  ASSERT_EQ(r.followers.size(), 1u);
  const FollowerFormation& f = r.followers[0];
  EXPECT_EQ(f.samples, 21);
  EXPECT_NEAR(f.distance_rms_m, 0, 1e-9);
  EXPECT_NEAR(f.slot_rms_m, 0, 1e-9);
  EXPECT_NEAR(r.min_separation_m, 15, 1e-9);
  EXPECT_NEAR(f.fix.p50_m, 1, 1e-9);
  EXPECT_NEAR(f.fix.tilt_p50_deg, 0.5, 1e-9);
  EXPECT_NEAR(r.leader_fix.p90_m, 0, 1e-9);
  EXPECT_NEAR(r.leader_fix.tilt_p90_deg, 0, 1e-9);
  EXPECT_NE(r.to_text().find("pitch/roll error p50 0.50 deg"), std::string::npos) << r.to_text();
  EXPECT_NE(r.to_json().find("\"tilt_p50_deg\": 0.500"), std::string::npos) << r.to_json();
  // Tracks without pitch and roll: no tilt error, and the text does not mention one.
  for (auto& s : follower.estimate) s.pitch_deg = s.roll_deg = NAN;
  const FormationReport no_tilt = evaluate_formation(leader, {follower});
  EXPECT_TRUE(std::isnan(no_tilt.followers[0].fix.tilt_p50_deg));
  EXPECT_EQ(no_tilt.to_text().find("f1: formation distance error RMS 0.00 m (max 0.00); slot error RMS 0.00 m "
                                   "(p50 0.00, max 0.00); own fix error p50 1.00 m, p90 1.00 m\n"),
            no_tilt.to_text().find("f1:"));
}

}  // namespace
}  // namespace skyfix
