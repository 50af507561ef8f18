// Config loading: TOML pipeline files into a GraphSpec, with every problem located.
//
//   include = ["rigs/sim_downward.toml"]   # merged first; this file's entries come after
//
//   [plugins]
//   path = ["../build/lib/skyfix/plugins"] # searched before SKYFIX_PLUGIN_PATH
//
//   [executor]
//   type = "replay"                         # see `skyfix describe executor`
//
//   [[node]]
//   name = "camera"
//   type = "image_folder"
//   path = "frames/"                        # relative paths resolve against this file
//
//   [[node]]
//   name = "log"
//   type = "csv_sink"
//   inputs = { in = "camera.image" }        # input port = "node.port" (or "node" if it has one output)
//   path = "out.csv"
//
// Overrides from the command line (--set camera.path=/data/frames, --set executor.speed=2)
// are applied after loading; a value that is not valid TOML is taken as a string.
// --set features.type=kaze puts another node type in a node's place, with its parameters.
// A list of stages (core/graph/inline_node.h) may hold inline tables with a type, each read as
// its stage text: [ "orb", { type = "sift", n_features = 1000 } ] -> ["orb", "sift n_features=1000"].
// TOML syntax errors and structural problems are reported as file:line:col diagnostics.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/config/graph_spec.h"

namespace skyfix {

// Loads `file` (and its includes). Problems go to `diagnostics`; the spec holds what could
// be read, so that later checks can still report their problems in the same pass.
GraphSpec load_config(const std::filesystem::path& file, Diagnostics& diagnostics);
// The same, from text; `name` is used in diagnostics and `base_dir` for relative paths.
GraphSpec parse_config(std::string_view text, const std::string& name, const std::filesystem::path& base_dir,
                       Diagnostics& diagnostics);
// Applies "node.param=value" overrides ("executor.param=value" for the executor).
void apply_overrides(GraphSpec& spec, const std::vector<std::string>& overrides, Diagnostics& diagnostics);

// A TOML file of tables ("sections") of plain values, for tools configured by several options
// structs (e.g. `skyfix simulate`): section name -> parameters with their locations. Keys
// outside `allowed` sections are errors with did-you-mean. Applies "section.key=value"
// overrides (paths in them relative to the working directory). An empty `file`: the overrides
// alone (a command whose flags are its whole config). Includes are not supported here. A
// top-level `kind` must be `kind`, the kind of config this command reads (config_kind.h).
std::map<std::string, ParamMap> load_sections(const std::filesystem::path& file, const std::string& kind,
                                              const std::vector<std::string>& allowed,
                                              const std::vector<std::string>& overrides, Diagnostics& diagnostics,
                                              std::map<std::string, SourceLocation>* section_where = nullptr);

// Parses one TOML value given as text ("3", "0.5", "[1,2]", "true"); unparseable text is a string.
ParamValue parse_value_text(const std::string& text);

}  // namespace skyfix
