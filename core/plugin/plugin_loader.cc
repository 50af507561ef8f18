#include "skyfix/core/plugin/plugin_loader.h"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <system_error>

#include "skyfix/core/base/log.h"
#include "skyfix/core/base/strings.h"

namespace fs = std::filesystem;

namespace skyfix {
namespace {

fs::path executable_dir() {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

void add_unique(std::vector<fs::path>& out, const fs::path& p) {
  if (p.empty()) return;
  const fs::path n = p.lexically_normal();
  if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
}

}  // namespace

std::vector<fs::path> PluginLoader::search_path(const std::vector<fs::path>& config_paths) {
  std::vector<fs::path> out;
  for (const auto& p : config_paths) add_unique(out, p);
  if (const char* env = std::getenv("SKYFIX_PLUGIN_PATH"))
    for (const auto& p : split(env, ':')) add_unique(out, p);
  // The libdir beside the running binary: the install libdir for an installed skyfix, the
  // build tree's for one run from build/bin. Then the configured install prefix.
  const fs::path exe = executable_dir();
  if (!exe.empty()) add_unique(out, exe / ".." / "lib" / "skyfix" / "plugins");
  add_unique(out, fs::path(SKYFIX_INSTALL_PREFIX) / SKYFIX_INSTALL_PLUGIN_DIR);
  add_unique(out, SKYFIX_BUILD_PLUGIN_DIR);
  return out;
}

void PluginLoader::load_all(const std::vector<fs::path>& config_paths, Diagnostics& diagnostics) {
  for (const auto& dir : search_path(config_paths)) {
    searched_.push_back(dir);
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir, ec))
      if (entry.path().extension() == ".so") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) load_library(f, diagnostics);
  }
}

bool PluginLoader::load_library(const fs::path& file, Diagnostics& diagnostics) {
  const SourceLocation where{file.string()};
  // A library of the same file name found earlier in the search path shadows this one.
  for (const auto& lib : libraries_)
    if (!lib.path.empty() && lib.path.filename() == file.filename()) {
      SKYFIX_LOG_DEBUG("plugin {} shadowed by {}", file.string(), lib.path.string());
      return true;
    }
  dlerror();
  void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);  // never dlclose'd: see header
  if (!handle) {
    const char* err = dlerror();
    failures_.push_back(file.string());
    diagnostics.error(where, std::string("cannot load plugin library: ") + (err ? err : "unknown dlopen error") +
                                 "; rebuild it against this skyfix, or remove it from the plugin search path");
    return false;
  }
  using EntryFn = const skyfix_plugin* (*)();
  auto entry = reinterpret_cast<EntryFn>(dlsym(handle, "skyfix_plugin_v1"));
  if (!entry) {
    failures_.push_back(file.string());
    diagnostics.error(where, "not a skyfix plugin: no symbol skyfix_plugin_v1 (declare it with SKYFIX_PLUGIN and "
                             "build with skyfix_add_plugin)");
    return false;
  }
  return add_plugin(entry(), file, diagnostics);
}

bool PluginLoader::register_static(const skyfix_plugin* plugin, Diagnostics& diagnostics) {
  return add_plugin(plugin, {}, diagnostics);
}

bool PluginLoader::add_plugin(const skyfix_plugin* p, const fs::path& file, Diagnostics& diagnostics) {
  const SourceLocation where{file.empty() ? std::string("<static plugin>") : file.string()};
  if (!p) {
    diagnostics.error(where, "skyfix_plugin_v1() returned null");
    return false;
  }
  if (p->abi_version != SKYFIX_PLUGIN_ABI_VERSION) {
    failures_.push_back(where.file);
    diagnostics.error(where, "plugin ABI version mismatch: expected " + std::to_string(SKYFIX_PLUGIN_ABI_VERSION) +
                                 ", found " + std::to_string(p->abi_version) +
                                 "; rebuild the plugin against this skyfix (" SKYFIX_VERSION_STRING ")");
    return false;
  }
  if (!p->compiler_tag || std::strcmp(p->compiler_tag, SKYFIX_COMPILER_TAG) != 0) {
    failures_.push_back(where.file);
    diagnostics.error(where, std::string("plugin built with another C++ ABI: expected compiler tag '") +
                                 SKYFIX_COMPILER_TAG + "', found '" + (p->compiler_tag ? p->compiler_tag : "(null)") +
                                 "'; rebuild it with the same compiler and standard library as skyfix");
    return false;
  }
  if (!p->framework_version || std::strcmp(p->framework_version, SKYFIX_VERSION_STRING) != 0)
    SKYFIX_LOG_WARN("{}: plugin built against skyfix {}, running with {}", where.file,
                    p->framework_version ? p->framework_version : "?", SKYFIX_VERSION_STRING);
  for (const auto& lib : libraries_)
    if (lib.name == p->name) {
      SKYFIX_LOG_DEBUG("plugin library '{}' from {} shadowed by {}", p->name, where.file, lib.path.string());
      return true;
    }

  PluginLibraryInfo info{p->name, p->version, p->license, p->doc, file, {}};
  bool ok = true;
  for (std::size_t i = 0; i < p->node_type_count; ++i) {
    try {
      registry_.add(p->node_types[i], p->name);
      info.types.push_back(p->node_types[i].contract.type);
    } catch (const Error& e) {
      diagnostics.error(where, e.what());
      ok = false;
    }
  }
  SKYFIX_LOG_DEBUG("loaded plugin library '{}' {} ({} types) from {}", info.name, info.version, info.types.size(),
                   where.file);
  libraries_.push_back(std::move(info));
  return ok;
}

std::string PluginLoader::unknown_type_message(std::string_view type) const {
  std::string msg = "unknown node type '" + std::string(type) + "'" + did_you_mean(type, registry_.names());
  std::vector<std::string> dirs;
  for (const auto& d : searched_) dirs.push_back(d.string());
  msg += " (searched: " + (dirs.empty() ? std::string("nothing") : join(dirs, ", "));
  if (!failures_.empty()) msg += "; libraries that failed to load: " + join(failures_, ", ");
  msg += "; `skyfix plugins` lists the known types)";
  return msg;
}

}  // namespace skyfix
