#include "skyfix/apps/cli_swarm.h"

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <iostream>
#include <random>
#include <thread>

#include "skyfix/apps/cli.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/core/config/config.h"
#include "skyfix/core/config/sections.h"
#include "skyfix/core/graph/file_checks.h"
#include "skyfix/core/graph/graph.h"
#include "skyfix/core/graph/registry.h"
#include "skyfix/estimators/evaluation/formation.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix::cli {
namespace {

namespace fs = std::filesystem;

struct SwarmOptions {
  fs::path leader, follower, output = "out/swarm/run", key_file;
  int followers = 1;
  int leader_port = 14610, follower_port = 14620;
  std::vector<std::string> leader_set, follower_set;
  double stop_after_s = 5;
  static void declare(Schema<SwarmOptions>& s) {
    s.param("leader", &SwarmOptions::leader).required().doc("the leader's agent config (configs/swarm/leader.toml)");
    s.param("follower", &SwarmOptions::follower)
        .required()
        .doc("the followers' agent config, run once per follower (configs/swarm/follower.toml)");
    s.param("followers", &SwarmOptions::followers).range(1, 20).doc("how many followers");
    s.param("output", &SwarmOptions::output)
        .doc("the run's folder: one folder per agent (its outputs), its log, formation.json and formation.png");
    s.param("key_file", &SwarmOptions::key_file)
        .required()
        .doc("the link key every agent signs with; made (32 random bytes, mode 600) when missing");
    s.param("leader_port", &SwarmOptions::leader_port).range(1, 65535).doc("UDP port the leader hears followers on");
    s.param("follower_port", &SwarmOptions::follower_port)
        .range(1, 65000)
        .doc("follower i hears the leader on follower_port + i");
    s.param("leader_set", &SwarmOptions::leader_set).doc("more overrides for the leader (node.param=value)");
    s.param("follower_set", &SwarmOptions::follower_set).doc("more overrides for every follower");
    s.param("stop_after_s", &SwarmOptions::stop_after_s)
        .range(0, 600)
        .unit("s")
        .doc("when the leader's run has ended, the followers are stopped (Ctrl-C: their files close) after this");
  }
};

struct LinksSection {
  double loss = 0;
  std::vector<double> outages;
  static void declare(Schema<LinksSection>& s) {
    s.param("loss", &LinksSection::loss).range(0, 1).doc("fault injection: fraction of datagrams lost on every link");
    s.param("outages", &LinksSection::outages)
        .doc("fault injection: start_s, end_s pairs (seconds after each link's first packet) with nothing sent");
  }
  void validate(std::vector<std::string>& problems) const {
    if (outages.size() % 2) problems.push_back("outages takes start_s, end_s pairs");
  }
};

// A node's parameter as configured, else its type's default (nullopt: neither).
std::optional<ParamValue> param_of(const GraphSpec& spec, const std::string& node, const std::string& key) {
  const NodeSpec* n = spec.find(node);
  if (!n) return std::nullopt;
  if (auto it = n->params.find(key); it != n->params.end()) return it->second.value;
  if (const auto* e = NodeRegistry::global().find(n->type))
    for (const auto& p : e->type.contract.params)
      if (p.name == key && p.default_value) return *p.default_value;
  return std::nullopt;
}
double number_of(const GraphSpec& spec, const std::string& node, const std::string& key, double fallback) {
  const auto v = param_of(spec, node, key);
  if (!v) return fallback;
  if (const auto* d = std::get_if<double>(&*v)) return *d;
  if (const auto* i = std::get_if<std::int64_t>(&*v)) return double(*i);
  return fallback;
}
std::string string_of(const GraphSpec& spec, const std::string& node, const std::string& key) {
  const auto v = param_of(spec, node, key);
  const auto* s = v ? std::get_if<std::string>(&*v) : nullptr;
  return s ? *s : "";
}

struct Agent {
  std::string name;
  fs::path config;
  std::vector<std::string> sets;
  fs::path dir, log, truth, fixes;
  pid_t pid = -1;
  int status = -1;
};

volatile std::sig_atomic_t g_interrupted = 0;
void on_signal(int) { g_interrupted = 1; }

void ensure_key(const fs::path& file) {
  if (fs::exists(file)) return;
  fs::create_directories(file.parent_path().empty() ? "." : file.parent_path());
  std::random_device rd;
  std::string key(32, '\0');
  for (auto& c : key) c = static_cast<char>(rd());
  std::ofstream(file, std::ios::binary) << key;
  ::chmod(file.c_str(), 0600);
  std::cerr << "swarm: made the link key " << file.string() << "\n";
}

// Relocates every sink's `path` into the agent's folder (same file name); remembers the truth
// and fix logs for the report.
void relocate_outputs(const GraphSpec& spec, Agent& a) {
  for (const auto& n : spec.nodes) {
    if (n.type.size() < 5 || n.type.compare(n.type.size() - 5, 5, "_sink") != 0) continue;
    const auto it = n.params.find("path");
    if (it == n.params.end()) continue;
    const auto* p = std::get_if<std::string>(&it->second.value);
    if (!p) continue;
    const fs::path out = fs::absolute(a.dir / fs::path(*p).filename());
    a.sets.push_back(n.name + ".path=" + out.string());
    if (n.name == "truth_log") a.truth = out;
    if (n.name == "fixes_log") a.fixes = out;
  }
}

pid_t spawn(const Agent& a) {
  // This very binary, by its real path (ps shows it), named skyfix. Everything the child needs
  // is made before fork(): between fork() and exec() only async-signal-safe calls.
  const fs::path self = fs::read_symlink("/proc/self/exe");
  std::vector<std::string> args{"skyfix", "run", a.config.string()};
  for (const auto& s : a.sets) args.insert(args.end(), {"--set", s});
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(const_cast<char*>(s.c_str()));
  argv.push_back(nullptr);
  const int fd = ::open(a.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error("cannot write the log " + a.log.string() + " of agent '" + a.name + "'");
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fd);
    throw Error("cannot start agent '" + a.name + "': fork failed");
  }
  if (pid == 0) {
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::setpgid(0, 0);  // the terminal's Ctrl-C reaches skyfix swarm, which stops the agents itself
    ::execv(self.c_str(), argv.data());
    ::_exit(127);
  }
  ::close(fd);
  return pid;
}

// Waits for `a` up to `timeout_s` (negative: for ever); true when it has ended.
bool wait_for(Agent& a, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (true) {
    int st = 0;
    const pid_t r = ::waitpid(a.pid, &st, WNOHANG);
    if (r == a.pid) {
      a.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      return true;
    }
    if (timeout_s >= 0 && std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (g_interrupted && timeout_s < 0) return false;
  }
}

AgentTracks tracks_of(const Agent& a) {
  AgentTracks t;
  t.name = a.name;
  if (!a.truth.empty() && fs::exists(a.truth)) t.truth = read_agent_track(a.truth);
  if (!a.fixes.empty() && fs::exists(a.fixes)) t.estimate = read_agent_track(a.fixes);
  return t;
}

// The agents of one swarm run, as `skyfix swarm` starts them: the leader first in the list.
struct SwarmPlan {
  std::vector<Agent> agents;
  std::vector<FormationOptions> slots;  // the followers' slots, in order
};

// Each agent's config and --set lines: ports, ids, the key, a follower's start at its slot
// behind the leader's start and heading, outputs under [swarm] output, the links' faults.
SwarmPlan plan_agents(const SwarmOptions& o, const LinksSection& faults, const GraphSpec& leader_spec,
                      const GraphSpec& follower_spec, bool validate_only) {
  SwarmPlan plan;
  const std::string key = "key_file=" + fs::absolute(o.key_file).string();
  plan.agents.resize(o.followers + 1);
  Agent& leader = plan.agents[0];
  leader.name = "leader", leader.config = o.leader;
  std::vector<std::string> ids, ports;
  for (int i = 1; i <= o.followers; ++i) {
    ids.push_back("\"f" + std::to_string(i) + "\"");
    if (i > 1) ports.push_back(std::to_string(o.follower_port + i));
  }
  leader.sets = {"state.agent_id=leader", "to_followers.port=" + std::to_string(o.follower_port + 1),
                 "to_followers.also_ports=[" + join(ports, ", ") + "]", "from_followers.port=" +
                 std::to_string(o.leader_port), "start.followers=[" + join(ids, ", ") + "]",
                 "to_followers." + key, "from_followers." + key};
  // The leader's start and heading place every follower at its slot.
  const Eigen::Vector2d leader_start(number_of(leader_spec, "vehicle", "start_east_m", 0),
                                     number_of(leader_spec, "vehicle", "start_north_m", 0));
  const double heading = number_of(leader_spec, "vehicle", "heading_deg", 0);
  FormationOptions shape;
  shape.shape = string_of(follower_spec, "follower", "shape");
  shape.distance_m = number_of(follower_spec, "follower", "distance_m", 15);
  shape.v_angle_deg = number_of(follower_spec, "follower", "v_angle_deg", 35);
  for (int i = 1; i <= o.followers; ++i) {
    Agent& f = plan.agents[i];
    f.name = "f" + std::to_string(i), f.config = o.follower;
    FormationOptions s = shape;
    s.index = i;
    plan.slots.push_back(s);
    const Eigen::Vector2d at = leader_start + formation_offset(s, heading);
    f.sets = {"state.agent_id=" + f.name, "ros2_pose.topic=/" + f.name + "/pose", "follower.index=" + std::to_string(i),
              "from_leader.port=" + std::to_string(o.follower_port + i), "to_leader.port=" +
              std::to_string(o.leader_port), "vehicle.start_east_m=" + format_number(at.x()),
              "vehicle.start_north_m=" + format_number(at.y()), "vehicle.heading_deg=" + format_number(heading),
              "vehicle.seed=" + std::to_string(i + 1), "from_leader." + key, "to_leader." + key};
  }
  std::vector<std::string> outages;
  for (double x : faults.outages) outages.push_back(format_number(x));
  for (auto& ag : plan.agents) {
    const bool is_leader = &ag == &plan.agents[0];
    ag.dir = o.output / ag.name;
    ag.log = o.output / (ag.name + ".log");
    if (!validate_only) fs::create_directories(ag.dir);
    relocate_outputs(is_leader ? leader_spec : follower_spec, ag);
    const auto& extra = is_leader ? o.leader_set : o.follower_set;
    ag.sets.insert(ag.sets.end(), extra.begin(), extra.end());
    const std::string sink = is_leader ? "to_followers" : "to_leader";
    ag.sets.push_back(sink + ".loss=" + format_number(faults.loss));
    ag.sets.push_back(sink + ".outages=[" + join(outages, ", ") + "]");
  }
  return plan;
}

// The commands a config's opening comment lists ("#   skyfix ..."): what makes its inputs.
std::vector<std::string> listed_commands(const std::string& config) {
  std::vector<std::string> out;
  std::ifstream f(config);
  for (std::string line; std::getline(f, line) && line.rfind("#", 0) == 0;) {
    const std::string t = trim(line.substr(1));
    const bool itself = t.find(fs::path(config).filename().string()) != std::string::npos;
    if (!itself && (t.rfind("skyfix ", 0) == 0 || t.rfind("make ", 0) == 0)) out.push_back(trim(t.substr(0, t.find("#"))));
  }
  return out;
}

// Every agent's graph as it will run, validated before any starts (its files too). A missing
// input is named, with the commands the swarm config lists to make it.
bool validate_agents(const std::string& config, const std::vector<Agent>& agents) {
  bool valid = true, missing = false;
  for (const auto& ag : agents) {
    Diagnostics ad;
    GraphSpec spec = load_config(ag.config, ad);
    apply_overrides(spec, ag.sets, ad);
    if (!ad.has_errors()) Graph::build(spec, NodeRegistry::global(), ad);
    if (!ad.has_errors()) check_graph_files(spec, NodeRegistry::global(), ad);
    for (const auto& i : ad.items()) {
      std::cerr << i.where.str() << ": error: " << ag.name << ": " << i.message << "\n";
      missing = missing || i.message.find("does not exist") != std::string::npos;
    }
    valid &= !ad.has_errors();
  }
  if (missing)
    if (const auto commands = listed_commands(config); !commands.empty()) {
      std::cerr << "skyfix swarm: a file the agents read does not exist yet; " << config
                << " is run after these commands:\n";
      for (const auto& c : commands) std::cerr << "  " << c << "\n";
    }
  return valid;
}

// Starts the agents (followers first: they hold until the leader's state arrives; the leader
// waits for them), waits for the leader's end (or Ctrl-C), then stops the followers. True when
// every agent ended well.
bool fly(std::vector<Agent>& agents, const SwarmOptions& o) {
  Agent& leader = agents[0];
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  for (std::size_t i = agents.size(); i-- > 0;) {
    agents[i].pid = spawn(agents[i]);
    std::cerr << fmt::format("swarm: started {} (pid {}), log {}\n", agents[i].name, agents[i].pid,
                             agents[i].log.string());
  }
  const auto t0 = std::chrono::steady_clock::now();
  while (!wait_for(leader, 1.0)) {
    if (g_interrupted) break;
    for (std::size_t i = 1; i < agents.size(); ++i)
      if (agents[i].status < 0 && wait_for(agents[i], 0))
        std::cerr << fmt::format("swarm: {} ended early (exit {}); see {}\n", agents[i].name, agents[i].status,
                                 agents[i].log.string());
  }
  if (g_interrupted) {
    std::cerr << "swarm: stopping every agent\n";
    for (auto& ag : agents)
      if (ag.status < 0) ::kill(ag.pid, SIGINT);
    wait_for(leader, 30);
  } else {
    std::cerr << fmt::format("swarm: the leader's run ended (exit {}) after {:.0f} s; stopping the followers\n",
                             leader.status,
                             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    std::this_thread::sleep_for(std::chrono::duration<double>(o.stop_after_s));
  }
  for (std::size_t i = 1; i < agents.size(); ++i)
    if (agents[i].status < 0) ::kill(agents[i].pid, SIGINT);
  for (std::size_t i = 1; i < agents.size(); ++i)
    if (agents[i].status < 0 && !wait_for(agents[i], 30)) {
      ::kill(agents[i].pid, SIGKILL);
      wait_for(agents[i], 5);
    }
  bool ok = leader.status == kOk;
  for (std::size_t i = 1; i < agents.size(); ++i) ok &= agents[i].status == kOk || agents[i].status == kInterrupted;
  if (!ok)
    for (const auto& ag : agents)
      std::cerr << fmt::format("swarm: {} exit {} (log {})\n", ag.name, ag.status, ag.log.string());
  return ok;
}

// The report, from the leader's take-off (its first half metre): formation.json and
// formation.png over the leader's world.
void report_formation(const SwarmPlan& plan, const GraphSpec& leader_spec, const SwarmOptions& o) {
  const Agent& leader = plan.agents[0];
  const AgentTracks lt = tracks_of(leader);
  std::vector<AgentTracks> ft;
  for (std::size_t i = 1; i < plan.agents.size(); ++i) {
    ft.push_back(tracks_of(plan.agents[i]));
    ft.back().slot = plan.slots[i - 1];
  }
  Timestamp from = kTimestampMin;
  for (const auto& s : lt.truth)
    if (!lt.truth.empty() && (s.en - lt.truth.front().en).norm() > 0.5) {
      from = s.t;
      break;
    }
  if (lt.truth.empty()) throw Error("the leader wrote no truth (" + leader.truth.string() + ")");
  const FormationReport r = evaluate_formation(lt, ft, from);
  std::ofstream(o.output / "formation.json") << r.to_json();
  std::unique_ptr<GeoRaster> map;
  const std::string world = string_of(leader_spec, "vehicle", "world");
  if (const NodeSpec* v = leader_spec.find("vehicle"); v && !world.empty()) {
    const auto it = v->params.find("world");
    const fs::path wp =
        it != v->params.end() && fs::path(world).is_relative() ? it->second.base_dir / world : fs::path(world);
    if (fs::exists(wp)) map = std::make_unique<GeoRaster>(GeoRaster::load(wp));
  }
  cv::imwrite((o.output / "formation.png").string(), plot_formation(lt, ft, r, map.get()));
  std::cout << r.to_text() << "wrote " << (o.output / "formation.json").string() << " and "
            << (o.output / "formation.png").string() << "\n";
}

int run_swarm(const std::string& config, const std::vector<std::string>& sets, bool validate_only,
              const std::function<void()>& load) {
  Diagnostics d;
  std::map<std::string, SourceLocation> where;
  const auto all = load_sections(config, "swarm", {"swarm", "links"}, sets, d, &where);
  SwarmOptions o;
  LinksSection faults;
  bind_section(all, where, "swarm", o, d);
  bind_section(all, where, "links", faults, d);
  for (const auto& i : d.items()) std::cerr << i.where.str() << ": error: " << i.message << "\n";
  if (d.has_errors()) return kInvalid;
  load();
  try {
    if (!validate_only) {
      ensure_key(o.key_file);
      fs::create_directories(o.output);
    }
    Diagnostics cd;
    GraphSpec leader_spec = load_config(o.leader, cd);
    apply_overrides(leader_spec, o.leader_set, cd);
    GraphSpec follower_spec = load_config(o.follower, cd);
    apply_overrides(follower_spec, o.follower_set, cd);
    for (const auto& i : cd.items()) std::cerr << i.where.str() << ": error: " << i.message << "\n";
    if (cd.has_errors()) return kInvalid;
    SwarmPlan plan = plan_agents(o, faults, leader_spec, follower_spec, validate_only);
    if (!validate_agents(config, plan.agents)) return kInvalid;
    if (validate_only) {
      std::cout << config << ": ok (a leader and " << o.followers << " follower" << (o.followers == 1 ? "" : "s")
                << ")\n";
      return kOk;
    }
    const bool ok = fly(plan.agents, o);
    report_formation(plan, leader_spec, o);
    if (g_interrupted) return kInterrupted;
    return ok ? kOk : kRunFailed;
  } catch (const std::exception& e) {
    std::cerr << "skyfix swarm: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

}  // namespace

std::vector<std::pair<std::string, std::vector<ParamSpec>>> swarm_schema() {
  return {{"swarm", Schema<SwarmOptions>::get().specs()}, {"links", Schema<LinksSection>::get().specs()}};
}

int validate_swarm(const std::string& config, const std::vector<std::string>& sets,
                   const std::function<void()>& load_plugins) {
  return run_swarm(config, sets, true, load_plugins);
}

std::function<int()> add_swarm_command(CLI::App& app, std::function<void()> load_plugins) {
  struct Args {
    std::string config;
    std::vector<std::string> sets;
    bool validate = false;
  };
  auto a = std::make_shared<Args>();
  auto* swarm = app.add_subcommand(
      "swarm", "start a leader and its followers, one process each, and report how the formation held");
  swarm->add_option("config", a->config, "swarm config: [swarm] and [links] (`skyfix describe swarm`)")->required();
  swarm->add_option("--set", a->sets, "override a key: section.key=value (repeatable)");
  swarm->add_flag("--validate", a->validate, "check the config and every agent's graph as it would run; start nothing");
  swarm->fallthrough();
  return [swarm, a, load_plugins]() { return *swarm ? run_swarm(a->config, a->sets, a->validate, load_plugins) : -1; };
}

}  // namespace skyfix::cli
