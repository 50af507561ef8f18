// Leader-follower formation, the swarm paper's equations (seed 002):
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
#pragma once

#include <Eigen/Core>

#include <string>

namespace skyfix {

struct FormationOptions {
  std::string shape = "line";  // line | v
  int index = 1;               // this follower's place, 1..N
  double distance_m = 15;      // D
  double v_angle_deg = 35;     // half-angle of the V, from straight behind
  double gain = 0.1;           // k of eq. 4, 1/s
  double max_speed_mps = 10;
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

}  // namespace skyfix
