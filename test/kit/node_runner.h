// NodeRunner: runs one node in isolation, from a TOML snippet, on canned input packets
// (after MediaPipe's CalculatorRunner).
//
//   NodeRunner r(R"(type = "resample")");
//   r.feed("trigger", Packet::make(10, msg::Scalar{0}));
//   r.feed("signal", Packet::make(0, msg::Scalar{0}));
//   r.feed("signal", Packet::make(20, msg::Scalar{2}));
//   r.run();
//   EXPECT_EQ(r.outputs("out")[0].get<msg::Scalar>().value, 1.0);
//
// The node runs inside a real graph under the replay executor (or realtime, via
// `executor(...)`), so input policies, bounds and drop counting apply as in production.
// Plugins are loaded once per process from the normal search path (SKYFIX_PLUGIN_PATH).
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "skyfix/core/graph/executor.h"
#include "skyfix/core/graph/registry.h"
#include "skyfix/core/msg/packet.h"

namespace skyfix::testing {

// Loads every plugin library in the search path into the global registry, once. Throws
// skyfix::Error listing the problems when a library fails to load.
void ensure_plugins_loaded();

// A whole graph from TOML text, as if read from `dir`/graph.toml (relative paths resolve
// against `dir`), run to the end. Throws ConfigError with every diagnostic when it is invalid.
RunStats run_graph_text(const std::string& toml, const std::filesystem::path& dir, const RunOptions& options = {});
// The stats row of the node named `name`; throws std::runtime_error when there is none.
const NodeRunStats& node_stats(const RunStats& stats, const std::string& name);

class NodeRunner {
 public:
  // `node_toml`: the body of a [[node]] table (type = "...", parameters). Relative paths
  // resolve against `base_dir` (default: the current directory).
  explicit NodeRunner(std::string node_toml, std::string base_dir = ".");

  NodeRunner& feed(const std::string& port, Packet p);
  template <class T>
  NodeRunner& feed(const std::string& port, Timestamp t, T value) {
    return feed(port, Packet::make(t, std::move(value)));
  }
  // Connects `port` to a stream that ends without any packet.
  NodeRunner& connect_empty(const std::string& port);
  // Extra [executor] settings as TOML lines, e.g. "type = \"realtime\"\nspeed = 0".
  NodeRunner& executor(std::string toml_lines);

  // Validates (throws ConfigError with every diagnostic) and runs to the end.
  const RunStats& run(const RunOptions& options = {});

  const std::vector<Packet>& outputs(const std::string& port) const;
  const RunStats& stats() const { return stats_; }
  // The node under test's own stats row.
  const NodeRunStats& node_stats() const;

 private:
  std::string node_toml_, base_dir_, executor_toml_;
  std::map<std::string, std::vector<Packet>> feeds_;
  std::map<std::string, std::shared_ptr<std::vector<Packet>>> outputs_;
  std::unique_ptr<NodeRegistry> registry_;
  RunStats stats_;
};

}  // namespace skyfix::testing
