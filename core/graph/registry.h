// NodeRegistry: every node type known to this process, by name, with the library it came from.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "skyfix/core/graph/node_type.h"

namespace skyfix {

class NodeRegistry {
 public:
  struct Entry {
    NodeType type;
    std::string library;  // the plugin library name ("skyfix_io"), or "<builtin>"
  };

  NodeRegistry() = default;
  // A registry that falls back to `parent` for names it does not hold itself.
  explicit NodeRegistry(const NodeRegistry* parent) : parent_(parent) {}

  // The process-wide registry the plugin loader fills.
  static NodeRegistry& global();

  // Adds a type; throws Error naming both libraries when the name is taken.
  void add(NodeType type, const std::string& library);
  const Entry* find(std::string_view name) const;
  std::vector<std::string> names() const;  // sorted, including the parent's
  std::vector<const Entry*> entries() const;

 private:
  const NodeRegistry* parent_ = nullptr;
  std::map<std::string, Entry, std::less<>> entries_;
};

}  // namespace skyfix
