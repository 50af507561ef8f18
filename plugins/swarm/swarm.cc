// Swarm nodes: agent_state (an agent's own pose as the AgentState it shares over a link) and
// swarm_follower (an adapter over FollowerPolicy, estimators/swarm/formation.h: the formation
// law, eq. 3 for the slot and eq. 4 for the speed; hold on a stale or lost leader). See docs/swarm.md.

#include <cmath>
#include <map>
#include <set>

#include "skyfix/core/base/log.h"
#include "skyfix/core/base/strings.h"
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
  using Options = FollowerOptions;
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
  SwarmFollower(const Options& o, const NodeContext& ctx) : name_(ctx.name), policy_(o) {}
  void process(const InputSet& in, Outputs& out) override {
    const Timestamp t = in.timestamp();
    const msg::AgentState* leader = in.has(1) ? &in.get<msg::AgentState>(1) : nullptr;
    const double age_s = leader ? ns_to_seconds(t - in[1].timestamp()) : INFINITY;
    const FollowerPolicy::Step s = policy_.step(in.get<msg::PoseEstimate>(0), leader, age_s);
    if (s.change == FollowerPolicy::Change::kHolding)
      SKYFIX_LOG_WARN("{}: holding position at t = {:.2f} s: {}", name_, ns_to_seconds(t), s.setpoint.reason);
    else if (s.change == FollowerPolicy::Change::kFollowingAgain)
      SKYFIX_LOG_INFO("{}: following again at t = {:.2f} s", name_, ns_to_seconds(t));
    out.emit("setpoint", t, s.setpoint);
  }

 private:
  std::string name_;
  FollowerPolicy policy_;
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
