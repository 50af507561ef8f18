#include "skyfix/core/graph/describe.h"

#include <fmt/format.h>

namespace skyfix {
namespace {

// "path (input file)" for a path parameter whose use is declared; else the type's name.
std::string type_str(const ParamSpec& p) {
  const std::string use = to_string(p.path_use);
  return use.empty() ? to_string(p.type) : std::string(to_string(p.type)) + " (" + use + ")";
}

std::string default_str(const ParamSpec& p) { return p.default_value ? format_value(*p.default_value) : "(required)"; }

std::string md_escape(std::string s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

}  // namespace

std::string params_text(const std::vector<ParamSpec>& params) {
  if (params.empty()) return "  (none)\n";
  std::string o;
  for (const auto& p : params) {
    o += fmt::format("  {:<20} {:<9} default {}", p.name, type_str(p), default_str(p));
    if (!p.unit.empty()) o += " " + p.unit;
    const std::string r = p.range_str();
    if (!r.empty()) o += ", " + r;
    o += "\n      " + p.doc + (p.interchangeable ? " [interchangeable]" : "") + "\n";
  }
  return o;
}

std::string describe_text(const NodeContract& c, const std::string& library) {
  std::string o = fmt::format("{}\n  {}\n", c.type, c.doc);
  if (!c.description.empty()) o += "\n" + c.description + "\n";
  o += fmt::format("\nLibrary: {}\n\nInputs:\n", library);
  if (c.inputs.empty()) o += c.recorder ? "  (none: a recorder, handed the packets of the ports it takes)\n" : "  (none: a source)\n";
  for (const auto& p : c.inputs)
    o += fmt::format("  {:<20} {:<14} {:<12}{}{} {}\n", p.name, p.type_str(), to_string(p.policy),
                     p.optional ? " optional" : "", p.lossless ? " lossless" : "", p.doc);
  o += "\nOutputs:\n";
  if (c.outputs.empty()) o += "  (none: a sink)\n";
  for (const auto& p : c.outputs) o += fmt::format("  {:<20} {:<14} {}\n", p.name, p.type_str(), p.doc);
  o += "\nParameters:\n" + params_text(c.params);
  return o;
}

std::string params_markdown(const std::vector<ParamSpec>& params) {
  if (params.empty()) return "No parameters.\n";
  std::string o = "| parameter | type | default | unit | range | description |\n|---|---|---|---|---|---|\n";
  for (const auto& p : params)
    o += fmt::format("| `{}` | {} | `{}` | {} | {} | {} |\n", p.name, type_str(p), md_escape(default_str(p)),
                     p.unit, md_escape(p.range_str()),
                     md_escape(p.doc) + (p.interchangeable ? " *(interchangeable: a map and its frames may differ)*" : ""));
  return o;
}

std::string describe_markdown(const NodeContract& c, const std::string& library) {
  std::string o = fmt::format("### `{}`\n\n{}\n\n", c.type, md_escape(c.doc));
  if (!c.description.empty()) o += c.description + "\n\n";
  o += fmt::format("Library: `{}`\n\n", library);
  if (!c.inputs.empty()) {
    o += "| input | type | policy | description |\n|---|---|---|---|\n";
    for (const auto& p : c.inputs)
      o += fmt::format("| `{}` | {} | {}{}{} | {} |\n", p.name, p.type_str(), to_string(p.policy),
                       p.optional ? ", optional" : "", p.lossless ? ", lossless" : "", md_escape(p.doc));
    o += "\n";
  }
  if (!c.outputs.empty()) {
    o += "| output | type | description |\n|---|---|---|\n";
    for (const auto& p : c.outputs) o += fmt::format("| `{}` | {} | {} |\n", p.name, p.type_str(), md_escape(p.doc));
    o += "\n";
  }
  o += params_markdown(c.params) + "\n";
  return o;
}

}  // namespace skyfix
