// Swarm nodes: agent_state (an agent's own pose as the AgentState it shares over a link) and
// swarm_follower (the leader-follower formation law of estimators/swarm/formation.h: eq. 3
// for the slot, eq. 4 for the speed; hold on a stale or lost leader). See docs/swarm.md.

#include <cmath>
#include <map>
#include <set>

#include "skyfix/core/base/log.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/estimators/swarm/formation.h"

namespace skyfix::swarm {
namespace {

class AgentStateNode final : public Node {
 public:
  struct Options {
    std::string agent_id;
    static void declare(Schema<Options>& s) {
      s.param("agent_id", &Options::agent_id)
          .required()
          .doc("this agent's name in the swarm (\"leader\", \"f1\", ...)");
    }
  };
  static constexpr const char* kType = "agent_state";
  static void declare(ContractBuilder& c) {
    c.doc("turns an agent's own pose (fusion, visual GPS) into the AgentState it shares with the swarm")
        .input<msg::PoseEstimate>("pose", InputPolicy::kAny, "the agent's own position estimate")
        .output<msg::AgentState>("state", "one per pose, at its timestamp, for udp_sink");
  }
  AgentStateNode(const Options& o, const NodeContext&) : o_(o) {}
  void process(const InputSet& in, Outputs& out) override {
    const auto& p = in.get<msg::PoseEstimate>(0);
    msg::AgentState s;
    s.agent_id = o_.agent_id;
    s.status = p.status;
    s.lat_deg = p.lat_deg, s.lon_deg = p.lon_deg, s.alt_m = p.alt_m;
    s.east_m = p.east_m, s.north_m = p.north_m, s.utm_zone = p.utm_zone, s.north_hemisphere = p.north_hemisphere;
    s.heading_deg = p.heading_deg;
    s.velocity_enu = p.velocity_enu;
    s.covariance_enu = p.covariance_enu;
    out.emit("state", in.timestamp(), s);
  }

 private:
  Options o_;
};

class SwarmFollower final : public Node {
 public:
  struct Options {
    std::string shape = "line";
    int index = 1;
    double distance_m = 15;
    double v_angle_deg = 35;
    double gain = 0.1;
    double max_speed_mps = 10;
    double altitude_offset_m = 0;
    double link_timeout_s = 1.0;
    static void declare(Schema<Options>& s) {
      s.param("shape", &Options::shape).choices({"line", "v"}).doc("formation: a line behind the leader, or a V");
      s.param("index", &Options::index).range(1, 100).doc("this follower's place in the formation, 1..N");
      s.param("distance_m", &Options::distance_m).range(0.5, 10000).unit("m").doc("D of eq. 3: spacing between slots");
      s.param("v_angle_deg", &Options::v_angle_deg)
          .range(0, 89)
          .unit("deg")
          .doc("V: the arms' angle from straight behind the leader");
      s.param("gain", &Options::gain).range(0, 10).unit("1/s").doc("k of eq. 4, V = V_L + k dL (the paper: 0.1)");
      s.param("max_speed_mps", &Options::max_speed_mps).range(0.1, 100).unit("m/s").doc("commanded speed limit");
      s.param("altitude_offset_m", &Options::altitude_offset_m)
          .range(-1000, 1000)
          .unit("m")
          .doc("this follower's altitude minus the leader's (the paper: follower 3 m, leader 4 m: -1)");
      s.param("link_timeout_s", &Options::link_timeout_s)
          .range(0.01, 3600)
          .unit("s")
          .doc("with no leader state newer than this, the follower holds where it is and says so");
    }
  };
  static constexpr const char* kType = "swarm_follower";
  static void declare(ContractBuilder& c) {
    c.doc("holds a formation slot behind a leader: the swarm paper's eq. 3 (slot) and eq. 4 (speed)")
        .input<msg::PoseEstimate>("self", InputPolicy::kAny, "this follower's own position (fusion, visual GPS)")
        .input<msg::AgentState>("leader", InputPolicy::kLatest, "the leader's shared state (udp_source)")
        .output<msg::Setpoint>("setpoint", "one per own pose: the slot and the velocity, or hold with the reason");
    c.description(
        "Slot (eq. 3): X_L - i D [sin psi_L, cos psi_L] for a line; a V puts rank ceil(i/2) on two arms "
        "at v_angle_deg. Speed (eq. 4): V = V_L + gain (slot - X), limited to max_speed_mps; the leader's "
        "position is carried forward by its velocity to the follower's time. It holds (mode \"hold\") "
        "when the leader's last state is older than link_timeout_s, when the leader or the follower "
        "has no fix; each change of mode is logged. See estimators/swarm/formation.h.");
  }
  SwarmFollower(const Options& o, const NodeContext& ctx)
      : name_(ctx.name), alt_offset_(o.altitude_offset_m), timeout_s_(o.link_timeout_s) {
    f_.shape = o.shape, f_.index = o.index, f_.distance_m = o.distance_m, f_.v_angle_deg = o.v_angle_deg;
    f_.gain = o.gain, f_.max_speed_mps = o.max_speed_mps;
  }
  void process(const InputSet& in, Outputs& out) override {
    const Timestamp t = in.timestamp();
    const auto& self = in.get<msg::PoseEstimate>(0);
    msg::Setpoint sp;
    if (self.status == msg::FixStatus::kOk) last_self_ = self;
    sp.utm_zone = last_self_.utm_zone, sp.north_hemisphere = last_self_.north_hemisphere;
    std::string hold;
    const msg::AgentState* leader = in.has(1) ? &in.get<msg::AgentState>(1) : nullptr;
    const double age_s = leader ? ns_to_seconds(t - in[1].timestamp()) : INFINITY;
    if (self.status != msg::FixStatus::kOk)
      hold = "own position: " + std::string(msg::to_string(self.status));
    else if (!leader)
      hold = "no leader state yet";
    else if (age_s > timeout_s_)
      hold = "no leader state for " + format_age(age_s) + " (link_timeout_s " + format_age(timeout_s_) + ")";
    else if (leader->status != msg::FixStatus::kOk)
      hold = "the leader has no fix (" + std::string(msg::to_string(leader->status)) + ")";
    else if (leader->utm_zone != self.utm_zone)
      hold = "the leader's position is in another frame (UTM zone " + std::to_string(leader->utm_zone) + ", ours " +
             std::to_string(self.utm_zone) + ")";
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
      const FollowerCommand c = follow(l, {self.east_m, self.north_m}, f_);
      sp.east_m = c.target.x(), sp.north_m = c.target.y();
      sp.up_m = leader->alt_m + v.z() * std::max(0.0, age_s) + alt_offset_;
      sp.velocity_enu = Eigen::Vector3d(c.velocity.x(), c.velocity.y(), 0);
      sp.heading_deg = l.heading_deg;
      sp.separation_m = c.separation_m;
      sp.along_error_m = c.along_error_m;
    }
    if (sp.mode != mode_ || (sp.mode == "hold" && hold_kind(sp.reason) != hold_kind(reason_))) {
      if (sp.mode == "hold")
        SKYFIX_LOG_WARN("{}: holding position at t = {:.2f} s: {}", name_, ns_to_seconds(t), sp.reason);
      else if (!mode_.empty())
        SKYFIX_LOG_INFO("{}: following again at t = {:.2f} s", name_, ns_to_seconds(t));
      mode_ = sp.mode, reason_ = sp.reason;
    }
    out.emit("setpoint", t, sp);
  }

 private:
  static std::string format_age(double s) { return format_fixed(s, 1) + " s"; }
  // The reason without its numbers: a hold that goes on is logged once.
  static std::string hold_kind(const std::string& r) { return r.substr(0, r.find_first_of("0123456789(")); }

  std::string name_;
  FormationOptions f_;
  double alt_offset_, timeout_s_;
  msg::PoseEstimate last_self_;
  std::string mode_, reason_;
};

// The start handshake: the leader takes off only after every follower has confirmed, by a
// state with a fix over the link.
class SwarmStart final : public Node {
 public:
  struct Options {
    std::vector<std::string> followers;
    static void declare(Schema<Options>& s) {
      s.param("followers", &Options::followers)
          .required()
          .doc("the agent ids that must confirm (a state with a fix) before the leader goes");
    }
    void validate(std::vector<std::string>& problems) const {
      if (followers.empty()) problems.push_back("followers lists no agent");
    }
  };
  static constexpr const char* kType = "swarm_start";
  static void declare(ContractBuilder& c) {
    c.doc("the start handshake: hold until every follower has confirmed, then go")
        .description("Each follower's AgentState with a fix (status ok) confirms it. Until all have, every "
                     "state that arrives yields a hold Setpoint naming who is missing; from then on, a follow "
                     "Setpoint (go). Feed it to the leader's vehicle (vehicle_sim wait_for_go = true) or "
                     "autopilot bridge. States of agents not listed are ignored (and named once in the log).")
        .input<msg::AgentState>("states", InputPolicy::kAny, "the followers' shared states (udp_source)")
        .output<msg::Setpoint>("setpoint", "hold (with who is missing) or go (mode follow)");
  }
  SwarmStart(const Options& o, const NodeContext& ctx) : name_(ctx.name) {
    for (const auto& f : o.followers) confirmed_[f] = false;
  }
  void process(const InputSet& in, Outputs& out) override {
    const auto& s = in.get<msg::AgentState>(0);
    auto it = confirmed_.find(s.agent_id);
    if (it == confirmed_.end()) {
      if (strangers_.insert(s.agent_id).second)
        SKYFIX_LOG_WARN("{}: a state from '{}', who is not in followers: ignored", name_, s.agent_id);
      return;
    }
    if (s.status == msg::FixStatus::kOk && !it->second) {
      it->second = true;
      SKYFIX_LOG_INFO("{}: '{}' confirmed at t = {:.2f} s", name_, s.agent_id, ns_to_seconds(in.timestamp()));
    }
    std::vector<std::string> missing;
    for (const auto& [id, ok] : confirmed_)
      if (!ok) missing.push_back(id);
    msg::Setpoint sp;
    if (missing.empty()) {
      if (!go_) SKYFIX_LOG_INFO("{}: every follower confirmed: go", name_);
      go_ = true;
    } else {
      sp.mode = "hold";
      sp.reason = "waiting for " + join(missing, ", ") + " (" + std::to_string(confirmed_.size() - missing.size()) +
                  " of " + std::to_string(confirmed_.size()) + " confirmed)";
    }
    out.emit("setpoint", in.timestamp(), sp);
  }

 private:
  std::string name_;
  std::map<std::string, bool> confirmed_;
  std::set<std::string> strangers_;
  bool go_ = false;
};

}  // namespace
}  // namespace skyfix::swarm

SKYFIX_PLUGIN(swarm, "0.1.0", "MIT", "swarm navigation: shared agent states and the leader-follower formation",
              skyfix::make_node_type<skyfix::swarm::AgentStateNode>(),
              skyfix::make_node_type<skyfix::swarm::SwarmFollower>(),
              skyfix::make_node_type<skyfix::swarm::SwarmStart>())
