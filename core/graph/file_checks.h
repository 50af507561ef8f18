// The files a pipeline names, checked before it runs (`skyfix validate`): every path
// parameter by its PathUse (an input exists and is readable, an output's folder exists or can
// be made and is writable), then each node type's own check_files (a raster or a database
// opens, a CSV has the columns asked for). Each problem is reported at the line of the
// parameter, with the path as written and as resolved, in the same pass as the config errors.
#pragma once

#include "skyfix/core/config/graph_spec.h"
#include "skyfix/core/graph/registry.h"

namespace skyfix {

// Checks the nodes of `spec` whose type is in `registry` and whose parameters pass their
// contract (the others are reported by Graph::build). Appends to `diagnostics`.
void check_graph_files(const GraphSpec& spec, const NodeRegistry& registry, Diagnostics& diagnostics);

// The problem with one path, or "" (`resolved` is absolute).
std::string check_path(const std::filesystem::path& resolved, PathUse use);

}  // namespace skyfix
