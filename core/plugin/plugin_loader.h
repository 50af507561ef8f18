// PluginLoader: finds plugin libraries, checks their ABI and registers their node types.
//
// Search order (first found wins for a given library name):
//   1. the config's [plugins] path entries (relative to the config file);
//   2. SKYFIX_PLUGIN_PATH, colon-separated;
//   3. the install libdir: ../lib/skyfix/plugins beside the running binary (for a binary in
//      build/bin that is the build tree's), then <install prefix>/lib/skyfix/plugins;
//   4. the build tree's lib/skyfix/plugins.
// Libraries open with RTLD_NOW | RTLD_LOCAL, so an undefined symbol fails at load time, and
// are never unloaded (node types and packets may outlive any scope that could unload them).
// A deployment binary can skip dlopen entirely: register_static(skyfix_plugin_io_v1()).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/graph/registry.h"
#include "skyfix/core/plugin/plugin_abi.h"

namespace skyfix {

struct PluginLibraryInfo {
  std::string name, version, license, doc;
  std::filesystem::path path;  // empty for statically registered libraries
  std::vector<std::string> types;
};

class PluginLoader {
 public:
  explicit PluginLoader(NodeRegistry& registry = NodeRegistry::global()) : registry_(registry) {}

  // The directories searched, in order, given the config's own entries.
  static std::vector<std::filesystem::path> search_path(const std::vector<std::filesystem::path>& config_paths = {});

  // Loads every plugin library in the search path. Problems (a library that fails to open, a
  // wrong ABI, a duplicate type) go to `diagnostics` as errors naming the file; loading goes
  // on with the other libraries.
  void load_all(const std::vector<std::filesystem::path>& config_paths, Diagnostics& diagnostics);
  // Loads one library file; returns false (with a diagnostic) on failure.
  bool load_library(const std::filesystem::path& file, Diagnostics& diagnostics);
  // Registers a plugin linked into this binary.
  bool register_static(const skyfix_plugin* plugin, Diagnostics& diagnostics);

  const std::vector<PluginLibraryInfo>& libraries() const { return libraries_; }
  const std::vector<std::filesystem::path>& searched() const { return searched_; }
  // "unknown node type 'x'; did you mean 'y'? ... searched: ..." for config errors.
  std::string unknown_type_message(std::string_view type) const;

 private:
  bool add_plugin(const skyfix_plugin* plugin, const std::filesystem::path& file, Diagnostics& diagnostics);

  NodeRegistry& registry_;
  std::vector<PluginLibraryInfo> libraries_;
  std::vector<std::filesystem::path> searched_;
  std::vector<std::string> failures_;
};

}  // namespace skyfix
