// Graph: a validated pipeline, ready to run.
//
// Graph::build() checks a GraphSpec against the node contracts in a registry, collecting
// every problem in one pass: unknown types and parameters (with did-you-mean), wrong value
// types, out-of-range values, missing required parameters, unknown ports, port type
// mismatches, unconnected required inputs, duplicate node names, cycles not closed by a
// declared back edge, and back edges that are not feedback ports. No node is
// created: that happens when an executor runs the graph.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "skyfix/core/config/graph_spec.h"
#include "skyfix/core/graph/registry.h"

namespace skyfix {

// How the graph is run: the [executor] table of a config.
struct ExecutorOptions {
  std::string type = "replay";
  double speed = 1.0;
  int threads = 2;
  int queue_size = 64;
  std::string drop_policy = "drop_oldest";
  std::string clock = "run";
  std::string end_with;
  std::string on_bad_input = "skip";
  double silence_timeout_s = 5;
  double watchdog_s = 5;
  static void declare(Schema<ExecutorOptions>& s);
};

class Graph {
 public:
  struct Endpoint {
    int node = -1;  // index into nodes()
    int port = -1;
    bool back = false;  // a back edge (into a feedback port): delivered at the receiver's next step
  };
  struct Node {
    NodeSpec spec;                        // as written (params checked and converted)
    const NodeRegistry::Entry* entry = nullptr;
    std::vector<Endpoint> input_from;     // per input port; node -1: unconnected
    std::vector<const MessageType*> output_types;  // resolved; nullptr: decided at run time
    std::vector<std::vector<Endpoint>> consumers;  // per output port
    const NodeContract& contract() const { return entry->type.contract; }
  };

  using UnknownTypeMessage = std::function<std::string(std::string_view type)>;

  // Validates `spec`. Returns nullptr when there were errors (all of them in `diagnostics`).
  static std::unique_ptr<Graph> build(const GraphSpec& spec, const NodeRegistry& registry, Diagnostics& diagnostics,
                                      const UnknownTypeMessage& unknown_type = {});

  const std::vector<Node>& nodes() const { return nodes_; }
  // Node indices such that every edge but the back edges goes from an earlier to a later position.
  const std::vector<int>& topological_order() const { return topo_; }
  const ExecutorOptions& executor() const { return executor_; }
  const std::filesystem::path& file() const { return file_; }
  const NodeRegistry& registry() const { return *registry_; }  // the one it was built from; must outlive it
  int find(std::string_view name) const;

  // Graphviz DOT: one box per node (type, name), one edge per connection labelled with ports and
  // type; back edges dashed.
  std::string to_dot() const;

 private:
  std::vector<Node> nodes_;
  std::vector<int> topo_;
  ExecutorOptions executor_;
  std::filesystem::path file_;
  const NodeRegistry* registry_ = nullptr;
};

// Checks `values` against `specs`: unknown names (did-you-mean), types, ranges and required
// fields. Converts values in place (an integer given for a double). `what` names the owner
// in messages ("node 'features' (sift)"); `owner_where` locates missing-parameter errors.
void check_params(const std::vector<ParamSpec>& specs, ParamMap& values, const std::string& what,
                  const SourceLocation& owner_where, Diagnostics& diagnostics);
// A node's parameters: check_params against its type's contract, then (when every field
// passed) the type's own cross-field check, each problem as "`what`: problem". False on errors.
bool check_node_params(const NodeType& type, ParamMap& values, const std::string& what, const SourceLocation& where,
                       Diagnostics& diagnostics);

}  // namespace skyfix
