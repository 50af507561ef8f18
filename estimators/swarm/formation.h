// Leader-follower formation, the swarm paper's equations (docs/references.md):
//
//   eq. 3  X_target = X_L - D [sin psi_L, cos psi_L]      (east, north; psi_L the leader's
//                                                          compass heading: D behind it)
//   eq. 4  V = V_L + k dL                                  (k = 0.1 in the paper)
//
// Eq. 4 is applied as a vector, V = V_L + k (X_target - X): along the leader's track its
// component is the paper's scalar law (dL the distance the follower lags its slot), across
// the track it pulls the follower onto the line. The speed is limited to max_speed_mps.
//
// Slots for N followers (index i = 1..N):
//   line   i D behind the leader, on its track;
//   v      rank r = ceil(i / 2) along two arms at +-v_angle_deg from straight behind, odd
//          indices on the left arm, even on the right: r D from the leader.
//
//   FormationOptions o;  o.shape = "v";  o.index = 2;
//   FollowerCommand c = follow(leader, follower_en, o);
//
// The follower's policy around the law (FollowerPolicy): it follows only while its own fix and
// a fresh leader state with a fix, in the same UTM zone, are at hand; otherwise it holds where
// it last knew itself, and says why.
#pragma once

#include <Eigen/Core>

#include <string>

#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/params/params.h"

namespace skyfix {

struct FormationOptions {
  std::string shape = "line";  // line | v
  int index = 1;               // this follower's place, 1..N
  double distance_m = 15;      // D
  double v_angle_deg = 35;     // half-angle of the V, from straight behind
  double gain = 0.1;           // k of eq. 4, 1/s
  double max_speed_mps = 10;
  template <class O>
  static void declare_fields(Schema<O>& s);
};

struct LeaderState {
  Eigen::Vector2d en = Eigen::Vector2d::Zero();        // east, north, m
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  // m/s
  double heading_deg = 0;                              // compass
};

struct FollowerCommand {
  Eigen::Vector2d target = Eigen::Vector2d::Zero();    // the slot, east/north
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  // the commanded velocity
  double along_error_m = 0;  // how far the follower lags its slot along the leader's track (dL)
  double separation_m = 0;   // distance to the leader
};

// The slot's offset from the leader (east, north) for a leader heading `heading_deg`.
Eigen::Vector2d formation_offset(const FormationOptions& o, double heading_deg);

// Eq. 3 and 4 for a follower at `follower_en`.
FollowerCommand follow(const LeaderState& leader, const Eigen::Vector2d& follower_en, const FormationOptions& o);

struct FollowerOptions : FormationOptions {
  double altitude_offset_m = 0;  // this follower's altitude minus the leader's
  double link_timeout_s = 1.0;   // an older leader state: hold
  template <class O>
  static void declare_fields(Schema<O>& s);
  static void declare(Schema<FollowerOptions>& s) { declare_fields(s); }
};

// One setpoint per own pose: follow (eq. 3 and 4, the leader carried forward by its velocity to
// the follower's time) or hold with the reason. `leader` is null before the first state;
// `leader_age_s` is how old it is at the pose's time.
class FollowerPolicy {
 public:
  explicit FollowerPolicy(const FollowerOptions& o) : o_(o) {}
  enum class Change { kNone, kHolding, kFollowingAgain };
  struct Step {
    msg::Setpoint setpoint;
    Change change = Change::kNone;  // the mode (or the kind of hold) changed with this pose: worth a log line
  };
  Step step(const msg::PoseEstimate& self, const msg::AgentState* leader, double leader_age_s);

 private:
  std::string hold_reason(const msg::PoseEstimate& self, const msg::AgentState* leader, double age_s) const;
  FollowerOptions o_;
  msg::PoseEstimate last_self_;
  std::string mode_, reason_;
};

template <class O>
void FormationOptions::declare_fields(Schema<O>& s) {
  using T = FormationOptions;
  s.template param<std::string>("shape", &T::shape).choices({"line", "v"}).doc("formation: a line behind the leader, or a V");
  s.template param<int>("index", &T::index).range(1, 100).doc("this follower's place in the formation, 1..N");
  s.template param<double>("distance_m", &T::distance_m)
      .range(0.5, 10000)
      .unit("m")
      .doc("D of eq. 3: spacing between slots");
  s.template param<double>("v_angle_deg", &T::v_angle_deg)
      .range(0, 89)
      .unit("deg")
      .doc("V: the arms' angle from straight behind the leader");
  s.template param<double>("gain", &T::gain).range(0, 10).unit("1/s").doc("k of eq. 4, V = V_L + k dL (the paper: 0.1)");
  s.template param<double>("max_speed_mps", &T::max_speed_mps).range(0.1, 100).unit("m/s").doc("commanded speed limit");
}

template <class O>
void FollowerOptions::declare_fields(Schema<O>& s) {
  using T = FollowerOptions;
  FormationOptions::declare_fields(s);
  s.template param<double>("altitude_offset_m", &T::altitude_offset_m)
      .range(-1000, 1000)
      .unit("m")
      .doc("this follower's altitude minus the leader's (the paper: follower 3 m, leader 4 m: -1)");
  s.template param<double>("link_timeout_s", &T::link_timeout_s)
      .range(0.01, 3600)
      .unit("s")
      .doc("with no leader state newer than this, the follower holds where it is and says so");
}

}  // namespace skyfix
