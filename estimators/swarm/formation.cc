#include "skyfix/estimators/swarm/formation.h"

#include <algorithm>
#include <cmath>

#include "skyfix/core/base/strings.h"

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

namespace {
std::string format_age(double s) { return format_fixed(s, 1) + " s"; }
// The reason without its numbers: a hold that goes on is one change, however long.
std::string hold_kind(const std::string& r) { return r.substr(0, r.find_first_of("0123456789(")); }
}  // namespace

std::string FollowerPolicy::hold_reason(const msg::PoseEstimate& self, const msg::AgentState* leader,
                                        double age_s) const {
  if (self.status != msg::FixStatus::kOk) return "own position: " + std::string(msg::to_string(self.status));
  if (!leader) return "no leader state yet";
  if (age_s > o_.link_timeout_s)
    return "no leader state for " + format_age(age_s) + " (link_timeout_s " + format_age(o_.link_timeout_s) + ")";
  if (leader->status != msg::FixStatus::kOk)
    return "the leader has no fix (" + std::string(msg::to_string(leader->status)) + ")";
  if (leader->utm_zone != self.utm_zone)
    return "the leader's position is in another frame (UTM zone " + std::to_string(leader->utm_zone) + ", ours " +
           std::to_string(self.utm_zone) + ")";
  return {};
}

FollowerPolicy::Step FollowerPolicy::step(const msg::PoseEstimate& self, const msg::AgentState* leader,
                                          double age_s) {
  Step st;
  msg::Setpoint& sp = st.setpoint;
  if (self.status == msg::FixStatus::kOk) last_self_ = self;
  sp.utm_zone = last_self_.utm_zone, sp.north_hemisphere = last_self_.north_hemisphere;
  const std::string hold = hold_reason(self, leader, age_s);
  if (!hold.empty()) {
    sp.mode = "hold";
    sp.reason = hold;
    sp.east_m = last_self_.east_m, sp.north_m = last_self_.north_m, sp.up_m = last_self_.alt_m;
    sp.velocity_enu.setZero();
    sp.heading_deg = last_self_.heading_deg;
  } else {
    LeaderState l;
    const Eigen::Vector3d v = leader->velocity_enu.allFinite() ? leader->velocity_enu : Eigen::Vector3d::Zero();
    l.velocity = v.head<2>();
    l.en = Eigen::Vector2d(leader->east_m, leader->north_m) + l.velocity * std::max(0.0, age_s);
    l.heading_deg = std::isfinite(leader->heading_deg) ? leader->heading_deg : 0;
    const FollowerCommand c = follow(l, {self.east_m, self.north_m}, o_);
    sp.east_m = c.target.x(), sp.north_m = c.target.y();
    sp.up_m = leader->alt_m + v.z() * std::max(0.0, age_s) + o_.altitude_offset_m;
    sp.velocity_enu = Eigen::Vector3d(c.velocity.x(), c.velocity.y(), 0);
    sp.heading_deg = l.heading_deg;
    sp.separation_m = c.separation_m;
    sp.along_error_m = c.along_error_m;
  }
  if (sp.mode != mode_ || (sp.mode == "hold" && hold_kind(sp.reason) != hold_kind(reason_))) {
    if (sp.mode == "hold")
      st.change = Change::kHolding;
    else if (!mode_.empty())
      st.change = Change::kFollowingAgain;
    mode_ = sp.mode, reason_ = sp.reason;
  }
  return st;
}

}  // namespace skyfix
