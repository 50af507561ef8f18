#include "skyfix/core/graph/file_checks.h"

#include <unistd.h>

#include <fstream>

#include "skyfix/core/graph/graph.h"

namespace fs = std::filesystem;

namespace skyfix {
namespace {

// The nearest folder that exists at or above `p`: where a new output would be created.
fs::path existing_ancestor(fs::path p) {
  std::error_code ec;
  while (!p.empty() && !fs::exists(p, ec)) {
    if (p == p.parent_path()) break;
    p = p.parent_path();
  }
  return p;
}

std::string writable_folder(const fs::path& dir) {
  const fs::path a = existing_ancestor(dir);
  std::error_code ec;
  if (a.empty()) return "cannot be created: no part of its folder exists";
  if (!fs::is_directory(a, ec)) return "cannot be created: '" + a.string() + "' is a file, not a folder";
  if (::access(a.c_str(), W_OK | X_OK) != 0)
    return a == dir ? "the folder is not writable"
                    : "'" + a.string() + "' is not writable, so the folder cannot be made";
  return "";
}

}  // namespace

std::string check_path(const fs::path& p, PathUse use) {
  std::error_code ec;
  const bool exists = fs::exists(p, ec);
  const bool dir = exists && fs::is_directory(p, ec);
  switch (use) {
    case PathUse::kNone:
      return "";
    case PathUse::kReadFile:
    case PathUse::kReadDir:
    case PathUse::kRead: {
      if (!exists) return "does not exist";
      if (use == PathUse::kReadFile && dir) return "is a folder, not a file";
      if (use == PathUse::kReadDir && !dir) return "is a file, not a folder";
      if (::access(p.c_str(), dir ? (R_OK | X_OK) : R_OK) != 0) return "is not readable (check its permissions)";
      if (!dir && !std::ifstream(p, std::ios::binary)) return "cannot be opened";
      return "";
    }
    case PathUse::kWriteFile: {
      if (dir) return "is a folder; give a file name";
      if (exists && ::access(p.c_str(), W_OK) != 0) return "exists and is not writable";
      return writable_folder(p.parent_path());
    }
    case PathUse::kWriteDir:
      if (exists && !dir) return "is a file, not a folder";
      return writable_folder(p);
  }
  return "";
}

void check_graph_files(const GraphSpec& spec, const NodeRegistry& registry, Diagnostics& d) {
  for (const auto& n : spec.nodes) {
    const auto* entry = n.type.empty() ? nullptr : registry.find(n.type);
    if (!entry) continue;
    ParamMap values = n.params;
    Diagnostics quiet;
    const std::string what = "node '" + n.name + "' (" + n.type + ")";
    if (!check_node_params(entry->type, values, what, n.where, quiet)) continue;  // Graph::build reports it
    bool ok = true;
    for (const auto& ps : entry->type.contract.params) {
      if (ps.path_use == PathUse::kNone) continue;
      auto it = values.find(ps.name);
      const ConfiguredParam p = it != values.end() ? it->second
                                : ps.default_value ? ConfiguredParam{*ps.default_value, n.where, n.base_dir}
                                                   : ConfiguredParam{std::string(), n.where, n.base_dir};
      const std::string written = std::get<std::string>(p.value);
      if (written.empty()) continue;  // unset: the node does without
      const SourceLocation& where = p.where;
      const fs::path resolved = fs::absolute(resolve_path(p)).lexically_normal();
      const std::string problem = check_path(resolved, ps.path_use);
      if (problem.empty()) continue;
      ok = false;
      d.error(where, "parameter '" + ps.name + "' of " + what + ": " + to_string(ps.path_use) + " '" + written + "' " +
                         problem + (written == resolved.string() ? "" : " (resolved: " + resolved.string() + ")"));
    }
    if (!ok || !entry->type.check_files) continue;
    for (const auto& item : entry->type.check_files(values).items) {
      auto it = values.find(item.param);
      d.error(it != values.end() ? it->second.where : n.where,
              "parameter '" + item.param + "' of " + what + ": " + item.message);
    }
  }
}

}  // namespace skyfix
