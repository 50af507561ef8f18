#include "skyfix/estimators/swarm/formation.h"

#include <cmath>

namespace skyfix {

Eigen::Vector2d formation_offset(const FormationOptions& o, double heading_deg) {
  // Straight behind the leader is bearing heading + 180.
  double bearing = heading_deg + 180, distance = o.index * o.distance_m;
  if (o.shape == "v") {
    const int rank = (o.index + 1) / 2;
    distance = rank * o.distance_m;
    // Left arm (odd): seen from the leader looking ahead, behind and to its left, i.e. the
    // bearing from behind turned clockwise (behind-left of a north-bound leader is south-west).
    bearing += (o.index % 2 == 1 ? 1 : -1) * o.v_angle_deg;
  }
  const double b = bearing * M_PI / 180;
  return distance * Eigen::Vector2d(std::sin(b), std::cos(b));
}

FollowerCommand follow(const LeaderState& leader, const Eigen::Vector2d& follower_en, const FormationOptions& o) {
  FollowerCommand c;
  c.target = leader.en + formation_offset(o, leader.heading_deg);  // eq. 3 (line, index 1: X_L - D [sin, cos])
  const double h = leader.heading_deg * M_PI / 180;
  const Eigen::Vector2d ahead(std::sin(h), std::cos(h));
  const Eigen::Vector2d to_slot = c.target - follower_en;
  c.along_error_m = to_slot.dot(ahead);
  c.separation_m = (leader.en - follower_en).norm();
  c.velocity = leader.velocity + o.gain * to_slot;  // eq. 4, as a vector
  const double speed = c.velocity.norm();
  if (speed > o.max_speed_mps) c.velocity *= o.max_speed_mps / speed;
  return c;
}

}  // namespace skyfix
