#include "skyfix/core/config/graph_spec.h"

namespace skyfix {

NodeSpec* GraphSpec::find(std::string_view name) {
  for (auto& n : nodes)
    if (n.name == name) return &n;
  return nullptr;
}
const NodeSpec* GraphSpec::find(std::string_view name) const { return const_cast<GraphSpec*>(this)->find(name); }

}  // namespace skyfix
