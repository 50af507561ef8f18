#include "skyfix/test/kit/node_runner.h"

#include <mutex>

#include "skyfix/core/config/config.h"
#include "skyfix/core/graph/graph.h"
#include "skyfix/core/plugin/plugin_loader.h"

namespace skyfix::testing {

void ensure_plugins_loaded() {
  static std::once_flag once;
  static std::string problems;
  std::call_once(once, [] {
    Diagnostics d;
    PluginLoader loader;
    loader.load_all({}, d);
    problems = d.str();
  });
  if (!problems.empty()) throw Error("plugin libraries failed to load:\n" + problems);
}

RunStats run_graph_text(const std::string& toml, const std::filesystem::path& dir, const RunOptions& options) {
  ensure_plugins_loaded();
  Diagnostics d;
  auto spec = parse_config(toml, (dir / "graph.toml").string(), dir, d);
  auto graph = Graph::build(spec, NodeRegistry::global(), d);
  if (!graph) throw ConfigError(d);
  return run_graph(*graph, options);
}

const NodeRunStats& node_stats(const RunStats& stats, const std::string& name) {
  for (const auto& n : stats.nodes)
    if (n.name == name) return n;
  throw std::runtime_error("no node '" + name + "' in the run's stats");
}

namespace {

// Emits canned packets, grouped by timestamp.
class FeedSource final : public Node {
 public:
  explicit FeedSource(std::vector<Packet> packets) : packets_(std::move(packets)) {}
  bool produce(Outputs& out) override {
    if (next_ < packets_.size()) out.emit(0, packets_[next_++]);
    return next_ < packets_.size();
  }

 private:
  std::vector<Packet> packets_;
  std::size_t next_ = 0;
};

class Collector final : public Node {
 public:
  explicit Collector(std::shared_ptr<std::vector<Packet>> sink) : sink_(std::move(sink)) {}
  void process(const InputSet& in, Outputs&) override { sink_->push_back(in[0]); }

 private:
  std::shared_ptr<std::vector<Packet>> sink_;
};

// A node of an internal type, named after it.
NodeSpec internal_node(const std::string& type) {
  NodeSpec n;
  n.name = type;
  n.type = type;
  n.where = {"<NodeRunner>"};
  return n;
}

}  // namespace

NodeRunner::NodeRunner(std::string node_toml, std::string base_dir)
    : node_toml_(std::move(node_toml)), base_dir_(std::move(base_dir)) {}

NodeRunner& NodeRunner::feed(const std::string& port, Packet p) {
  feeds_[port].push_back(std::move(p));
  return *this;
}

NodeRunner& NodeRunner::connect_empty(const std::string& port) {
  feeds_[port];
  return *this;
}

NodeRunner& NodeRunner::executor(std::string toml_lines) {
  executor_toml_ = std::move(toml_lines);
  return *this;
}

const RunStats& NodeRunner::run(const RunOptions& options) {
  ensure_plugins_loaded();
  std::string text = "[executor]\n" + executor_toml_ + "\n[[node]]\nname = \"under_test\"\n" + node_toml_ + "\n";
  Diagnostics d;
  GraphSpec spec = parse_config(text, "<NodeRunner>", base_dir_, d);
  if (d.has_errors()) throw ConfigError(d);
  registry_ = std::make_unique<NodeRegistry>(&NodeRegistry::global());
  const NodeRegistry::Entry* target = registry_->find(spec.nodes.at(0).type);
  if (!target) throw Error("NodeRunner: unknown node type '" + spec.nodes.at(0).type + "'");
  const NodeContract& tc = target->type.contract;

  int k = 0;
  for (const auto& [port, packets] : feeds_) {
    NodeType t;
    t.contract.type = "_feed_" + std::to_string(k++);
    const int in = tc.input_index(port);
    const MessageType* type = !packets.empty() ? packets.front().type() : (in >= 0 ? tc.inputs[in].type : nullptr);
    t.contract.outputs.push_back({"out", type, "", "", InputPolicy::kAny, false, "canned packets"});
    t.create = [packets = packets](const ParamMap&, const NodeContext&) -> std::unique_ptr<Node> {
      return std::make_unique<FeedSource>(packets);
    };
    registry_->add(t, "<NodeRunner>");
    spec.nodes.push_back(internal_node(t.contract.type));
    spec.nodes[0].inputs.push_back({port, t.contract.type, "out", {"<NodeRunner>"}});
    // A feedback port is fed as the back edge it is in a loop: each packet reaches the node
    // before its next step.
    if (in >= 0 && tc.inputs[in].policy == InputPolicy::kFeedback)
      spec.nodes[0].back_edges.emplace_back(port, SourceLocation{"<NodeRunner>"});
  }
  outputs_.clear();
  for (const auto& out : tc.outputs) {
    auto sink = std::make_shared<std::vector<Packet>>();
    outputs_[out.name] = sink;
    NodeType t;
    t.contract.type = "_collect_" + out.name;
    t.contract.inputs.push_back({"in", nullptr, "", "", InputPolicy::kAny, false, "collected"});
    t.create = [sink](const ParamMap&, const NodeContext&) -> std::unique_ptr<Node> {
      return std::make_unique<Collector>(sink);
    };
    registry_->add(t, "<NodeRunner>");
    NodeSpec n = internal_node(t.contract.type);
    n.inputs.push_back({"in", "under_test", out.name, {"<NodeRunner>"}});
    spec.nodes.push_back(n);
  }
  auto graph = Graph::build(spec, *registry_, d);
  if (!graph) throw ConfigError(d);
  stats_ = run_graph(*graph, options);
  return stats_;
}

const std::vector<Packet>& NodeRunner::outputs(const std::string& port) const {
  auto it = outputs_.find(port);
  if (it == outputs_.end()) throw Error("NodeRunner: no output port '" + port + "' (or run() was not called)");
  return *it->second;
}

const NodeRunStats& NodeRunner::node_stats() const {
  for (const auto& n : stats_.nodes)
    if (n.name == "under_test") return n;
  throw Error("NodeRunner: run() was not called");
}

}  // namespace skyfix::testing
