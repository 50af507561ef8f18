#include "skyfix/core/graph/registry.h"

#include <algorithm>

namespace skyfix {

NodeRegistry& NodeRegistry::global() {
  static NodeRegistry r;
  return r;
}

void NodeRegistry::add(NodeType type, const std::string& library) {
  const std::string name = type.contract.type;
  if (name.empty()) throw Error("plugin library '" + library + "' declares a node type with an empty name");
  if (const Entry* e = find(name))
    throw Error("node type '" + name + "' is declared by two plugin libraries: '" + e->library + "' and '" + library +
                "'; remove one of them from the plugin search path or rename the type");
  entries_.emplace(name, Entry{std::move(type), library});
}

const NodeRegistry::Entry* NodeRegistry::find(std::string_view name) const {
  auto it = entries_.find(name);
  if (it != entries_.end()) return &it->second;
  return parent_ ? parent_->find(name) : nullptr;
}

std::vector<std::string> NodeRegistry::names() const {
  std::vector<std::string> out;
  for (const auto* e : entries()) out.push_back(e->type.contract.type);
  return out;
}

std::vector<const NodeRegistry::Entry*> NodeRegistry::entries() const {
  std::vector<const Entry*> out = parent_ ? parent_->entries() : std::vector<const Entry*>{};
  for (const auto& [name, e] : entries_)
    if (!parent_ || !parent_->find(name)) out.push_back(&e);
  std::sort(out.begin(), out.end(), [](auto* a, auto* b) { return a->type.contract.type < b->type.contract.type; });
  return out;
}

}  // namespace skyfix
