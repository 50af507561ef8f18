#include "skyfix/core/config/config_kind.h"

#include <toml++/toml.h>

#include "skyfix/core/base/strings.h"

namespace skyfix {

const std::vector<ConfigKind>& config_kinds() {
  static const std::vector<ConfigKind> kinds{
      {"pipeline", "skyfix run", "a graph of nodes (also skyfix validate, graph, skyfix-deploy)"},
      {"simulate", "skyfix simulate", "a synthetic world and flight: a dataset folder with its truth"},
      {"georef", "skyfix georef", "a direct-georeferencing job: photos, track, camera, ground, selection"},
      {"db-prepare", "skyfix db prepare", "reference views from a mapping flight into a map database"},
      {"swarm", "skyfix swarm", "a leader and followers, each a pipeline in its own process, joined by links"},
      {"bench", "skyfix bench", "a features x matchers x filters x data sets comparison"},
      {"rig", "", "cameras: intrinsics, mounts, positions; a pipeline's `rig` parameter names it"},
  };
  return kinds;
}

const ConfigKind* find_config_kind(const std::string& name) {
  for (const auto& k : config_kinds())
    if (name == k.name) return &k;
  return nullptr;
}

namespace {
std::vector<std::string> kind_names() {
  std::vector<std::string> v;
  for (const auto& k : config_kinds()) v.push_back(k.name);
  return v;
}
}  // namespace

std::string config_kind_of(const std::filesystem::path& file, Diagnostics& d) {
  toml::table root;
  try {
    root = toml::parse_file(file.string());
  } catch (const toml::parse_error&) {
    return "pipeline";  // the loader reports the syntax error where it is
  } catch (const std::exception& e) {
    d.error({file.string()}, e.what());
    return "";
  }
  const toml::node* k = root.get("kind");
  if (!k) return "pipeline";
  const SourceLocation where{file.string(), static_cast<int>(k->source().begin.line),
                             static_cast<int>(k->source().begin.column)};
  const auto* s = k->as_string();
  if (!s || !find_config_kind(s->get())) {
    d.error(where, "kind must be one of " + join(kind_names(), ", ") +
                       (s ? did_you_mean(s->get(), kind_names()) : std::string(" (a string)")));
    return "";
  }
  return s->get();
}

void check_config_kind(const std::string& found, const SourceLocation& where, const std::string& expected,
                       Diagnostics& d) {
  if (found == expected) return;
  const ConfigKind* f = find_config_kind(found);
  const ConfigKind* e = find_config_kind(expected);
  if (!f) {
    d.error(where, "kind = \"" + found + "\" names no kind of config" + did_you_mean(found, kind_names()) +
                       " (this command reads kind = \"" + expected + "\")");
    return;
  }
  const std::string read_by = *f->command ? std::string(", read by `") + f->command + " FILE`" : std::string();
  d.error(where, std::string("this is a ") + f->name + " config (" + f->what + ")" + read_by + "; " +
                     (e ? std::string("`") + e->command + "` reads kind = \"" + e->name + "\"" : ""));
}

}  // namespace skyfix
