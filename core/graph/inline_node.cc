#include "skyfix/core/graph/inline_node.h"

#include <algorithm>

#include "skyfix/core/base/strings.h"
#include "skyfix/core/config/config.h"
#include "skyfix/core/graph/graph.h"

namespace skyfix {

namespace {
// Splits at spaces outside quotes and brackets.
std::vector<std::string> tokens(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  int depth = 0;
  char quote = 0;
  for (char ch : text) {
    if (quote) {
      if (ch == quote) quote = 0;
    } else if (ch == '"' || ch == '\'') {
      quote = ch;
    } else if (ch == '[' || ch == '{') {
      ++depth;
    } else if ((ch == ']' || ch == '}') && depth > 0) {
      --depth;
    } else if ((ch == ' ' || ch == '\t') && depth == 0) {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
      continue;
    }
    cur += ch;
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

// "query (Features), train (Features)", or "none".
std::string ports_str(const std::vector<PortSpec>& ports) {
  std::string s;
  for (const auto& p : ports) s += (s.empty() ? "" : ", ") + p.name + " (" + p.type_str() + ")";
  return s.empty() ? "none" : s;
}
}  // namespace

StageSpec StageSpec::parse(const std::string& text, const SourceLocation& where) {
  StageSpec s;
  Diagnostics d;
  const auto t = tokens(text);
  if (t.empty() || t[0].find('=') != std::string::npos)
    d.error(where, "stage '" + text + "': begins with a node type (e.g. \"sift n_features=1000\")");
  for (std::size_t i = 0; i < t.size() && !d.has_errors(); ++i) {
    if (i == 0) {
      s.type = t[0];
      continue;
    }
    const auto eq = t[i].find('=');
    if (eq == std::string::npos || eq == 0) {
      d.error(where, "stage '" + text + "': '" + t[i] + "' is not key=value");
      continue;
    }
    s.params[trim(t[i].substr(0, eq))] = ConfiguredParam{parse_value_text(trim(t[i].substr(eq + 1))), where, {}};
  }
  if (d.has_errors()) throw ConfigError(d);
  return s;
}

std::string StageSpec::str() const {
  std::string out = type;
  for (const auto& [k, p] : params) out += " " + k + "=" + format_value(p.value);
  return out;
}


std::string resolved_params(const NodeContract& contract, const ParamMap& params, bool only_meaningful) {
  std::vector<ParamSpec> specs = contract.params;
  std::sort(specs.begin(), specs.end(), [](const ParamSpec& a, const ParamSpec& b) { return a.name < b.name; });
  std::string out;
  for (const auto& s : specs) {
    if (only_meaningful && s.interchangeable) continue;
    const auto it = params.find(s.name);
    const std::string v = it != params.end() ? format_value(it->second.value)
                          : s.default_value  ? format_value(*s.default_value)
                                             : "";
    out += (out.empty() ? "" : " ") + s.name + "=" + v;
  }
  return out;
}

const NodeRegistry::Entry* check_stage(const NodeRegistry& registry, StageSpec& stage, const std::string& what,
                                       const SourceLocation& where, Diagnostics& d) {
  // Unlocated (a command-line option, code): the location names the owner instead.
  const bool located = !where.file.empty();
  const SourceLocation at = located ? where : SourceLocation{"<" + what + ">"};
  const std::string prefix = located ? what + ": " : "";
  const auto* e = registry.find(stage.type);
  if (!e) {
    d.error(at, prefix + "unknown node type '" + stage.type + "'" + did_you_mean(stage.type, registry.names()) +
                    " (`skyfix plugins` lists the types; a plugin's directory goes in SKYFIX_PLUGIN_PATH)");
    return nullptr;
  }
  for (auto& [k, p] : stage.params)
    if (p.where.file.empty()) p.where = at;
  return check_node_params(e->type, stage.params, prefix + "stage '" + stage.type + "'", at, d) ? e : nullptr;
}

const NodeRegistry::Entry& require_stage(const NodeRegistry& registry, StageSpec& stage, const std::string& what,
                                         const SourceLocation& where) {
  Diagnostics d;
  const auto* e = check_stage(registry, stage, what, where, d);
  if (!e) throw ConfigError(d);
  return *e;
}

void stage_does_not_fit(const std::string& what, const StageSpec& stage, const NodeContract& contract,
                        const SourceLocation& where, const std::string& role, const std::string& needs) {
  Diagnostics d;
  d.error(where.file.empty() ? SourceLocation{"<" + what + ">"} : where,
          what + ": node type '" + stage.type + "' does not fit" + (role.empty() ? "" : " " + role) + ": it takes " +
              ports_str(contract.inputs) + " and emits " + ports_str(contract.outputs) + "; " + needs);
  throw ConfigError(d);
}

InlineNode::InlineNode(const NodeRegistry& registry, StageSpec stage, std::string name, std::filesystem::path base_dir)
    : stage_(std::move(stage)) {
  entry_ = &require_stage(registry, stage_, name.empty() ? "stage" : "stage '" + name + "'", {});
  NodeContext ctx;
  ctx.name = name.empty() ? stage_.type : name;
  ctx.config_dir = std::move(base_dir);
  ctx.registry = &registry;
  node_ = entry_->type.create(stage_.params, ctx);
}

std::vector<std::vector<Packet>> InlineNode::process(Timestamp t, std::vector<Packet> inputs, std::size_t trigger_port) {
  const NodeContract& c = contract();
  if (inputs.size() != c.inputs.size())
    throw Error("stage '" + stage_.type + "': " + std::to_string(inputs.size()) + " inputs given, it has " +
                std::to_string(c.inputs.size()));
  slots_ = std::move(inputs);
  InputSet in(&c, &slots_);
  in.reset(t, trigger_port);
  Outputs out(&c);
  node_->process(in, out);
  std::vector<std::vector<Packet>> emitted(c.outputs.size());
  for (auto& [port, p] : out.pending()) emitted[port].push_back(std::move(p));
  slots_.clear();
  return emitted;
}

}  // namespace skyfix
