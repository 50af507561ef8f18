#include "skyfix/apps/bench/bench_config.h"

#include <toml++/toml.h>

namespace skyfix::cli::bench {
namespace {
template <class T>
struct Tag {
  using type = T;
};
}  // namespace

std::vector<fs::path> bench_plugin_paths(const fs::path& file) {
  std::vector<fs::path> out;
  try {
    const toml::table t = toml::parse_file(file.string());
    if (const auto* a = t["plugins"]["path"].as_array())
      for (const auto& e : *a)
        if (const auto* str = e.as_string()) {
          const fs::path p = str->get();
          out.push_back(p.is_absolute() ? p : (file.parent_path() / p).lexically_normal());
        }
  } catch (const std::exception&) {
  }
  return out;
}

bool is_bench_section(const std::string& name) {
  return std::find(kSections.begin(), kSections.end(), name) != kSections.end();
}

BenchConfig load_bench(const fs::path& file, const std::vector<std::string>& sets, Diagnostics& d) {
  BenchConfig c;
  std::vector<std::string> allowed = kSections;
  try {
    for (auto&& [k, v] : toml::parse_file(file.string()))
      if (!is_bench_section(std::string(k.str()))) allowed.emplace_back(k.str());
  } catch (const toml::parse_error&) {
    // load_sections reports it with its location
  } catch (const std::exception& e) {
    d.error({file.string()}, e.what());
    return c;
  }
  if (!fs::exists(file)) {
    d.error({file.string()}, "no such file");
    return c;
  }
  const auto all = load_sections(file, "bench", allowed, sets, d, &c.where);
  bind_section(all, c.where, "bench", c.bench, d);
  PluginsSection plugins;
  bind_section(all, c.where, "plugins", plugins, d);
  bind_section(all, c.where, "matrix", c.matrix, d);
  bind_section(all, c.where, "queries", c.queries, d);
  bind_section(all, c.where, "map", c.map, d);
  bind_section(all, c.where, "tile_matcher", c.tile_matcher, d);
  if (all.count("tile_matcher")) c.tile_matcher_params = all.at("tile_matcher");
  bind_section(all, c.where, "rotation", c.rotation, d);
  const SourceLocation matrix_at = c.where.count("matrix") ? c.where["matrix"] : SourceLocation{file.string()};
  if (all.count("matrix") && all.at("matrix").count("datasets")) {
    // The data set names even when another [matrix] key is wrong, so that their checks still run.
    Diagnostics ignored;
    MatrixSection names;
    bind_section({{"matrix", {{"datasets", all.at("matrix").at("datasets")}}}}, c.where, "matrix", names, ignored);
    c.matrix.datasets = names.datasets;
  }
  if (c.matrix.datasets.empty()) d.error(matrix_at, "[matrix]: `datasets` names no data set (e.g. datasets = [\"synthetic\"])");
  // Feature stages: every name checked against the node types (plugins included) now, before
  // any data set is loaded.
  // Where a key was written (else its section, else the file), for its stages' messages.
  auto key_where = [&](const char* section, const char* key) {
    if (all.count(section) && all.at(section).count(key)) return all.at(section).at(key).where;
    return c.where.count(section) ? c.where[section] : SourceLocation{file.string()};
  };
  // One stage of kind S (FeatureStage, MatcherStage, FilterStage) from its text; its problems
  // are reported at the key that named it, and null is returned.
  auto make_stage = [&](auto tag, const char* section, const char* key, const std::string& text) {
    using S = typename decltype(tag)::type;
    const SourceLocation at = key_where(section, key);
    try {
      return std::make_shared<const S>(NodeRegistry::global(), StageSpec::parse(text, at),
                                       std::string("[") + section + "] " + key, at);
    } catch (const ConfigError& e) {
      for (const auto& item : e.diagnostics().items()) d.error(item.where.file.empty() ? at : item.where, item.message);
      return std::shared_ptr<const S>();
    }
  };
  for (const std::string& text : c.matrix.matchers)
    if (!contains(kBuiltinMatchers, text))
      if (auto s = make_stage(Tag<MatcherStage>{}, "matrix", "matchers", text)) c.cell_stages[text].matcher = s;
  for (const std::string& text : c.matrix.filters)
    if (!contains(kBuiltinFilters, text))
      if (auto s = make_stage(Tag<FilterStage>{}, "matrix", "filters", text)) c.cell_stages[text].filter = s;
  for (const auto& [section, list] : {std::pair<const char*, const std::vector<std::string>*>{"matrix", &c.matrix.features},
                                      {"rotation", &c.rotation.features}})
    for (const std::string& text : *list)
      if (!c.stages.count(text))
        if (auto s = make_stage(Tag<FeatureStage>{}, section, "features", text == "rootsift" ? "sift rootsift=true" : text))
          c.stages.emplace(text, stage_features(*s, text));
  if (c.rotation.datasets.empty()) c.rotation.datasets = c.matrix.datasets;
  std::vector<std::string> used = c.matrix.datasets;
  for (const auto& r : c.rotation.datasets)
    if (std::find(used.begin(), used.end(), r) == used.end()) used.push_back(r);
  for (const auto& name : used) {
    if (is_bench_section(name)) {
      d.error(matrix_at, "data set name '" + name + "' is a section of the bench itself; pick another name");
      continue;
    }
    if (!all.count(name)) {
      std::vector<std::string> present;
      for (const auto& [k, v] : all)
        if (!is_bench_section(k)) present.push_back(k);
      d.error(matrix_at, "data set '" + name + "' has no [" + name + "] section" + did_you_mean(name, present));
      continue;
    }
    DatasetSection ds;
    bind_section(all, c.where, name, ds, d);
    c.datasets.emplace_back(name, ds);
  }
  // Sections not named in the lists are data sets too, defined for --set: checked, not run.
  for (const auto& [k, v] : all)
    if (!is_bench_section(k) && std::find(used.begin(), used.end(), k) == used.end()) {
      DatasetSection ds;
      bind_section(all, c.where, k, ds, d);
    }
  return c;
}

}  // namespace skyfix::cli::bench
