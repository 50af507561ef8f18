#include "skyfix/core/config/config.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "skyfix/core/base/strings.h"
#include "skyfix/core/config/config_kind.h"

namespace fs = std::filesystem;

namespace skyfix {
namespace {

const std::vector<std::string> kTopLevelKeys = {"kind", "include", "plugins", "executor", "node"};
const std::vector<std::string> kPluginKeys = {"path"};
constexpr int kMaxIncludeDepth = 16;

SourceLocation loc(const toml::source_region& r, const std::string& fallback) {
  SourceLocation l;
  l.file = r.path ? *r.path : fallback;
  l.line = static_cast<int>(r.begin.line);
  l.column = static_cast<int>(r.begin.column);
  return l;
}

// A TOML value as a ParamValue; nullopt (with a diagnostic) for tables, dates and mixed arrays.
std::optional<ParamValue> to_param_value(const toml::node& n, const SourceLocation& where, const std::string& what,
                                         Diagnostics& d) {
  if (auto v = n.as_boolean()) return ParamValue{v->get()};
  if (auto v = n.as_integer()) return ParamValue{std::int64_t{v->get()}};
  if (auto v = n.as_floating_point()) return ParamValue{v->get()};
  if (auto v = n.as_string()) return ParamValue{v->get()};
  if (auto a = n.as_array()) {
    bool all_int = true, all_num = true, all_str = true;
    for (const auto& e : *a) {
      all_int &= e.is_integer();
      all_num &= e.is_number();
      all_str &= e.is_string();
    }
    if (a->empty()) return ParamValue{std::vector<std::string>{}};
    if (all_int) {
      std::vector<std::int64_t> out;
      for (const auto& e : *a) out.push_back(e.as_integer()->get());
      return ParamValue{out};
    }
    if (all_num) {
      std::vector<double> out;
      for (const auto& e : *a) out.push_back(e.value<double>().value_or(0.0));
      return ParamValue{out};
    }
    if (all_str) {
      std::vector<std::string> out;
      for (const auto& e : *a) out.push_back(e.as_string()->get());
      return ParamValue{out};
    }
    // A list of stages (inline_node.h): strings, and inline tables { type = "...", k = v }
    // written as their stage text "type k=v".
    bool stages = true;
    for (const auto& e : *a) stages &= e.is_string() || (e.is_table() && e.as_table()->get_as<std::string>("type"));
    if (stages) {
      std::vector<std::string> out;
      for (const auto& e : *a) {
        if (e.is_string()) {
          out.push_back(e.as_string()->get());
          continue;
        }
        const auto& t = *e.as_table();
        std::string text = t.get_as<std::string>("type")->get();
        for (auto&& [k, v] : t) {
          if (k.str() == "type") continue;
          const auto pv = to_param_value(v, where, what + "." + std::string(k.str()), d);
          if (!pv) return std::nullopt;
          text += " " + std::string(k.str()) + "=" + format_value(*pv);
        }
        out.push_back(text);
      }
      return ParamValue{out};
    }
    d.error(where, what + ": a list must hold only numbers, only strings, or stages (strings and inline tables "
                          "with a type: { type = \"sift\", n_features = 1000 })");
    return std::nullopt;
  }
  d.error(where, what + ": unsupported value (tables and dates are not parameters)");
  return std::nullopt;
}

// A node's sync_tolerance_s, from its table or --set: NaN when the value was not a number.
void set_sync_tolerance(NodeSpec& n, double s, const SourceLocation& where, Diagnostics& d) {
  if (!std::isfinite(s) || s < 0 || s > 3600) {
    d.error(where, "sync_tolerance_s must be a number of seconds from 0 to 3600 (0: equal timestamps only)");
    return;
  }
  n.sync_tolerance_s = s;
  n.sync_tolerance_where = where;
}

// A node's on_bad_input, from its table or --set.
void set_on_bad_input(NodeSpec& n, const std::string* value, const SourceLocation& where, Diagnostics& d) {
  if (!value || (*value != "skip" && *value != "fail")) {
    d.error(where, "on_bad_input must be \"skip\" (count a record the node cannot use and go on) or \"fail\" (end "
                   "the run)");
    return;
  }
  n.on_bad_input = *value;
  n.on_bad_input_where = where;
}

// A file's top-level `kind` against the kind its reader takes: false, and reported, when the
// file is another kind of config (its other keys would then be noise).
bool kind_matches(const toml::table& root, const std::string& file, const std::string& expected, Diagnostics& d) {
  const toml::node* k = root.get("kind");
  if (!k) return true;
  const int before = d.error_count();
  if (const auto* str = k->as_string()) check_config_kind(str->get(), loc(k->source(), file), expected, d);
  else d.error(loc(k->source(), file), "kind must be a string (\"" + expected + "\" for this command)");
  return d.error_count() == before;
}

class Loader {
 public:
  Loader(GraphSpec& spec, Diagnostics& d) : spec_(spec), d_(d) {}

  void load_file(const fs::path& file, const SourceLocation& included_from, int depth) {
    const fs::path canonical = fs::weakly_canonical(file);
    if (depth > kMaxIncludeDepth || active_.count(canonical)) {
      d_.error(included_from, "include cycle: '" + file.string() + "' includes itself (directly or indirectly)");
      return;
    }
    std::ifstream in(file);
    if (!in) {
      d_.error(included_from.file.empty() ? SourceLocation{file.string()} : included_from,
               "cannot open config file '" + file.string() + "'");
      return;
    }
    std::stringstream ss;
    ss << in.rdbuf();
    active_.insert(canonical);
    parse_text(ss.str(), file.string(), file.parent_path(), depth);
    active_.erase(canonical);
  }

  void parse_text(std::string_view text, const std::string& name, const fs::path& base_dir, int depth) {
    toml::table root;
    try {
      root = toml::parse(text, name);
    } catch (const toml::parse_error& e) {
      d_.error(loc(e.source(), name), std::string("TOML syntax: ") + std::string(e.description()));
      return;
    }
    // Includes first, so this file's nodes follow the included ones.
    if (auto* inc = root.get("include")) {
      const SourceLocation where = loc(inc->source(), name);
      std::vector<const toml::node*> items;
      if (auto* a = inc->as_array())
        for (const auto& e : *a) items.push_back(&e);
      else
        items.push_back(inc);
      for (const auto* e : items) {
        if (!e->is_string()) {
          d_.error(loc(e->source(), name), "include: expects a file name or a list of file names");
          continue;
        }
        fs::path p = e->as_string()->get();
        load_file(p.is_absolute() ? p : base_dir / p, loc(e->source(), name), depth + 1);
      }
      (void)where;
    }
    if (!kind_matches(root, name, "pipeline", d_)) return;
    for (auto&& [key, value] : root) {
      const std::string k(key.str());
      const SourceLocation where = loc(key.source(), name);
      if (k == "include" || k == "kind") continue;
      if (k == "plugins") parse_plugins(value, where, name, base_dir);
      else if (k == "executor") parse_executor(value, where, name, base_dir);
      else if (k == "node") parse_nodes(value, where, name, base_dir);
      else
        d_.error(where, "unknown top-level key '" + k + "'" + did_you_mean(k, kTopLevelKeys) +
                            " (a pipeline config holds include, [plugins], [executor] and [[node]] tables; "
                            "`skyfix simulate`, `skyfix bench` and `skyfix georef` read configs of their own)");
    }
  }

 private:
  void parse_plugins(const toml::node& value, const SourceLocation& where, const std::string& name,
                     const fs::path& base_dir) {
    const auto* t = value.as_table();
    if (!t) return d_.error(where, "[plugins] must be a table");
    for (auto&& [key, v] : *t) {
      const std::string k(key.str());
      if (k != "path") {
        d_.error(loc(key.source(), name), "unknown key '" + k + "' in [plugins]" + did_you_mean(k, kPluginKeys));
        continue;
      }
      std::vector<const toml::node*> items;
      if (auto* a = v.as_array())
        for (const auto& e : *a) items.push_back(&e);
      else
        items.push_back(&v);
      for (const auto* e : items) {
        if (!e->is_string()) {
          d_.error(loc(e->source(), name), "[plugins] path: expects a directory or a list of directories");
          continue;
        }
        fs::path p = e->as_string()->get();
        spec_.plugin_paths.push_back(p.is_absolute() ? p : (base_dir / p).lexically_normal());
      }
    }
  }

  void parse_executor(const toml::node& value, const SourceLocation& where, const std::string& name,
                      const fs::path& base_dir) {
    const auto* t = value.as_table();
    if (!t) return d_.error(where, "[executor] must be a table");
    spec_.executor_where = loc(t->source(), name);
    for (auto&& [key, v] : *t) {
      const SourceLocation w = loc(v.source(), name);
      const std::string k(key.str());
      if (auto pv = to_param_value(v, w, "executor." + k, d_))
        spec_.executor[k] = ConfiguredParam{*pv, w, base_dir};
    }
  }

  void parse_nodes(const toml::node& value, const SourceLocation& where, const std::string& name,
                   const fs::path& base_dir) {
    const auto* a = value.as_array();
    if (!a || !a->is_array_of_tables())
      return d_.error(where, "nodes are declared as [[node]] tables (an array of tables), each with name and type");
    for (const auto& e : *a) parse_node(*e.as_table(), name, base_dir);
  }

  void parse_node(const toml::table& t, const std::string& file, const fs::path& base_dir) {
    NodeSpec n;
    n.where = loc(t.source(), file);
    n.base_dir = base_dir;
    for (auto&& [key, v] : t) {
      const std::string k(key.str());
      const SourceLocation w = loc(v.source(), file);
      if (k == "name" || k == "type") {
        if (!v.is_string()) {
          d_.error(w, "node " + k + " must be a string");
          continue;
        }
        (k == "name" ? n.name : n.type) = v.as_string()->get();
        if (k == "type") n.type_where = w;
        if (k == "name") n.where = w;
      } else if (k == "inputs") {
        parse_inputs(v, w, file, n);
      } else if (k == "back_edges") {
        const auto* a = v.as_array();
        bool ok = a != nullptr;
        if (a)
          for (const auto& e : *a) {
            if (!e.is_string()) {
              ok = false;
              break;
            }
            n.back_edges.emplace_back(e.as_string()->get(), loc(e.source(), file));
          }
        if (!ok) d_.error(w, "back_edges must list input ports of this node: back_edges = [\"port\"]");
      } else if (k == "sync_tolerance_s") {
        const auto x = v.value<double>();
        set_sync_tolerance(n, x.value_or(NAN), w, d_);
      } else if (k == "on_bad_input") {
        const auto x = v.value<std::string>();
        set_on_bad_input(n, x ? &*x : nullptr, w, d_);
      } else if (auto pv = to_param_value(v, w, "parameter '" + k + "'", d_)) {
        n.params[k] = ConfiguredParam{*pv, w, base_dir};
      }
    }
    if (n.name.empty()) {
      d_.error(n.where, "node has no name; add name = \"...\"");
      n.name = "<unnamed node at line " + std::to_string(n.where.line) + ">";
    } else {
      check_node_name(n.name, n.where);
    }
    if (n.type.empty()) {
      d_.error(n.where, "node '" + n.name + "' has no type; add type = \"...\" (`skyfix plugins` lists them)");
      n.type_where = n.where;
    }
    spec_.nodes.push_back(std::move(n));
  }

  void check_node_name(const std::string& name, const SourceLocation& where) {
    for (char c : name)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) {
        d_.error(where, "node name '" + name + "' may hold only letters, digits, '_' and '-'");
        return;
      }
  }

  void parse_inputs(const toml::node& v, const SourceLocation& where, const std::string& file, NodeSpec& n) {
    const auto* t = v.as_table();
    if (!t) return d_.error(where, "inputs must be a table: inputs = { port = \"node.port\" }");
    for (auto&& [key, ref] : *t) {
      const SourceLocation w = loc(ref.source(), file);
      if (!ref.is_string()) {
        d_.error(w, "input '" + std::string(key.str()) + "' must name its source as \"node.port\"");
        continue;
      }
      const std::string s = ref.as_string()->get();
      InputRef r;
      r.port = std::string(key.str());
      r.where = w;
      const auto dot = s.find('.');
      r.from_node = s.substr(0, dot);
      r.from_port = dot == std::string::npos ? "" : s.substr(dot + 1);
      if (r.from_node.empty()) {
        d_.error(w, "input '" + r.port + "': \"" + s + "\" names no node; write \"node.port\"");
        continue;
      }
      n.inputs.push_back(std::move(r));
    }
  }

  GraphSpec& spec_;
  Diagnostics& d_;
  std::set<fs::path> active_;
};

}  // namespace

GraphSpec load_config(const fs::path& file, Diagnostics& diagnostics) {
  GraphSpec spec;
  spec.file = file;
  Loader(spec, diagnostics).load_file(file, SourceLocation{}, 0);
  return spec;
}

GraphSpec parse_config(std::string_view text, const std::string& name, const fs::path& base_dir,
                       Diagnostics& diagnostics) {
  GraphSpec spec;
  spec.file = name;
  Loader(spec, diagnostics).parse_text(text, name, base_dir, 0);
  return spec;
}

std::map<std::string, ParamMap> load_sections(const fs::path& file, const std::string& kind,
                                              const std::vector<std::string>& allowed,
                                              const std::vector<std::string>& overrides, Diagnostics& d,
                                              std::map<std::string, SourceLocation>* section_where) {
  std::map<std::string, ParamMap> out;
  const std::string name = file.string();
  toml::table root;  // no file: the overrides alone
  if (!file.empty()) try {
      root = toml::parse_file(name);
    } catch (const toml::parse_error& e) {
      d.error(loc(e.source(), name), std::string("TOML syntax: ") + std::string(e.description()));
      return out;
    }
  if (!kind_matches(root, name, kind, d)) return out;
  for (auto&& [key, value] : root) {
    const std::string k(key.str());
    const SourceLocation where = loc(key.source(), name);
    if (k == "kind") continue;
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) {
      d.error(where, "unknown section '" + k + "'" + did_you_mean(k, allowed) + " (sections: " + join(allowed, ", ") + ")");
      continue;
    }
    const auto* t = value.as_table();
    if (!t) {
      d.error(where, "'" + k + "' must be a table: [" + k + "]");
      continue;
    }
    if (section_where) (*section_where)[k] = loc(t->source(), name);
    auto& params = out[k];
    for (auto&& [pk, pv] : *t) {
      const SourceLocation w = loc(pv.source(), name);
      if (auto v = to_param_value(pv, w, k + "." + std::string(pk.str()), d))
        params[std::string(pk.str())] = ConfiguredParam{*v, w, file.parent_path()};
    }
  }
  for (const auto& o : overrides) {
    const SourceLocation where{"<command line: --set " + o + ">"};
    const auto eq = o.find('='), dot = o.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot > eq) {
      d.error(where, "--set expects section.key=value");
      continue;
    }
    const std::string section = o.substr(0, dot);
    if (std::find(allowed.begin(), allowed.end(), section) == allowed.end()) {
      d.error(where, "--set: unknown section '" + section + "'" + did_you_mean(section, allowed));
      continue;
    }
    out[section][trim(o.substr(dot + 1, eq - dot - 1))] =
        ConfiguredParam{parse_value_text(trim(o.substr(eq + 1))), where, fs::current_path()};
  }
  return out;
}

ParamValue parse_value_text(const std::string& text) {
  try {
    const toml::table t = toml::parse("v = " + text);
    Diagnostics ignored;
    if (auto v = to_param_value(*t.get("v"), {}, "", ignored)) return *v;
  } catch (const toml::parse_error&) {
  }
  return ParamValue{text};
}

void apply_overrides(GraphSpec& spec, const std::vector<std::string>& overrides, Diagnostics& d) {
  for (const auto& o : overrides) {
    const SourceLocation where{"<command line: --set " + o + ">"};
    const auto eq = o.find('=');
    const auto dot = o.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot > eq) {
      d.error(where, "--set expects node.param=value");
      continue;
    }
    const std::string node = o.substr(0, dot), param = trim(o.substr(dot + 1, eq - dot - 1));
    const ParamValue value = parse_value_text(trim(o.substr(eq + 1)));
    const fs::path cwd = fs::current_path();
    if (node == "executor") {
      spec.executor[param] = ConfiguredParam{value, where, cwd};
      continue;
    }
    NodeSpec* n = spec.find(node);
    if (!n) {
      std::vector<std::string> names;
      for (const auto& x : spec.nodes) names.push_back(x.name);
      d.error(where, "--set: no node named '" + node + "'" + did_you_mean(node, names));
      continue;
    }
    if (param == "type" && std::holds_alternative<std::string>(value)) {
      n->type = std::get<std::string>(value);  // another node type in this place (same parameters)
      n->type_where = where;
      continue;
    }
    if (param == "sync_tolerance_s") {
      const double* x = std::get_if<double>(&value);
      const std::int64_t* i = std::get_if<std::int64_t>(&value);
      set_sync_tolerance(*n, x ? *x : i ? static_cast<double>(*i) : NAN, where, d);
      continue;
    }
    if (param == "on_bad_input") {
      set_on_bad_input(*n, std::get_if<std::string>(&value), where, d);
      continue;
    }
    n->params[param] = ConfiguredParam{value, where, cwd};  // command-line paths are relative to the shell
  }
}

}  // namespace skyfix
