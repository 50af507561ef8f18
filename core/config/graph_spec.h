// GraphSpec: a pipeline as written, before validation: nodes, parameters, connections, and
// where each was written. Built from TOML by load_config(), or in code (tests, NodeRunner).
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/params/params.h"

namespace skyfix {

struct InputRef {
  std::string port;       // input port of this node
  std::string from_node;  // upstream node name
  std::string from_port;  // upstream output port; empty: the upstream's only output
  SourceLocation where;
};

struct NodeSpec {
  std::string name;
  std::string type;
  SourceLocation where;       // the [[node]] header
  SourceLocation type_where;  // the type = "..." value
  ParamMap params;
  std::vector<InputRef> inputs;
  // back_edges = ["port", ...]: the input ports of this node that close a loop (feedback
  // ports); each name with where it was written.
  std::vector<std::pair<std::string, SourceLocation>> back_edges;
  // sync_tolerance_s = 0.01: this node's sync inputs pair packets up to this far apart (s);
  // 0 (the default): equal timestamps only. `where` is empty when it was not written.
  double sync_tolerance_s = 0;
  SourceLocation sync_tolerance_where;
  // on_bad_input = "skip" | "fail": what a record this node cannot use does (bad_input.h);
  // empty: the [executor] on_bad_input.
  std::string on_bad_input;
  SourceLocation on_bad_input_where;
  std::filesystem::path base_dir;  // directory of the file that declared the node
};

struct GraphSpec {
  std::filesystem::path file;  // the top config file ("" when built in code)
  std::vector<NodeSpec> nodes;
  ParamMap executor;           // [executor] table, checked against ExecutorOptions
  SourceLocation executor_where;
  std::vector<std::filesystem::path> plugin_paths;  // [plugins] path, resolved

  NodeSpec* find(std::string_view name);
  const NodeSpec* find(std::string_view name) const;
};

}  // namespace skyfix
