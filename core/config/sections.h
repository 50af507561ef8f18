// Binding one section of a sectioned TOML file (load_sections) to an options struct: every
// key checked against the struct's schema (unknown keys with did-you-mean, types, ranges),
// then its cross-field validate(). Problems go to `diagnostics` with their locations; `out`
// keeps its defaults when there are any.
//
//   auto all = load_sections(file, {"world", "flight"}, overrides, d, &where);
//   bind_section(all, where, "world", options.world, d);
#pragma once

#include <map>
#include <string>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/graph/graph.h"
#include "skyfix/core/params/params.h"

namespace skyfix {

template <class O>
void bind_section(const std::map<std::string, ParamMap>& all, const std::map<std::string, SourceLocation>& where,
                  const std::string& name, O& out, Diagnostics& d) {
  ParamMap p = all.count(name) ? all.at(name) : ParamMap{};
  const SourceLocation w = where.count(name) ? where.at(name) : SourceLocation{};
  Diagnostics local;
  check_params(Schema<O>::get().specs(), p, "[" + name + "]", w, local);
  if (!local.has_errors())
    for (const auto& problem : validate_options(Schema<O>::get().bind(p))) local.error(w, "[" + name + "]: " + problem);
  for (const auto& i : local.items()) d.error(i.where, i.message);
  if (!local.has_errors()) out = Schema<O>::get().bind(p);
}

}  // namespace skyfix
