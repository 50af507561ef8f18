#include "skyfix/core/msg/message.h"

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <mutex>

namespace skyfix {
namespace {
struct Registry {
  std::mutex mutex;
  std::map<std::string, std::unique_ptr<MessageType>, std::less<>> types;
};
Registry& registry() {
  static Registry r;
  return r;
}
}  // namespace

const MessageType* intern_message_type(const MessageType& proto) {
  auto& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  auto it = r.types.find(proto.name);
  if (it != r.types.end()) return it->second.get();
  auto [pos, _] = r.types.emplace(proto.name, std::make_unique<MessageType>(proto));
  return pos->second.get();
}

const MessageType* find_message_type(std::string_view name) {
  auto& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  auto it = r.types.find(name);
  return it == r.types.end() ? nullptr : it->second.get();
}

std::vector<const MessageType*> registered_message_types() {
  auto& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<const MessageType*> out;
  for (auto& [_, t] : r.types) out.push_back(t.get());
  return out;
}

std::string format_number(double v) {
  if (std::isnan(v)) return {};
  return fmt::format("{}", v);
}

}  // namespace skyfix
