#include "skyfix/core/graph/contract.h"

namespace skyfix {

const char* to_string(InputPolicy p) {
  switch (p) {
    case InputPolicy::kAny: return "any";
    case InputPolicy::kSync: return "sync";
    case InputPolicy::kLatest: return "latest";
    case InputPolicy::kInterpolate: return "interpolate";
    case InputPolicy::kFeedback: return "feedback";
  }
  return "?";
}

ContractBuilder& ContractBuilder::lossless() {
  if (!c_.inputs.empty()) c_.inputs.back().lossless = true;
  return *this;
}

std::string PortSpec::type_str() const {
  if (type) return type->name;
  if (!same_as.empty()) return "same as input '" + same_as + "'";
  if (!type_param.empty()) return "named by '" + type_param + "'";
  return "any";
}

bool NodeContract::is_source() const {
  if (recorder) return false;
  for (const auto& p : inputs)
    if (p.policy != InputPolicy::kFeedback) return false;
  return true;
}

static int index_of(const std::vector<PortSpec>& ports, std::string_view name) {
  for (std::size_t i = 0; i < ports.size(); ++i)
    if (ports[i].name == name) return static_cast<int>(i);
  return -1;
}
int NodeContract::input_index(std::string_view name) const { return index_of(inputs, name); }
int NodeContract::output_index(std::string_view name) const { return index_of(outputs, name); }

static std::vector<std::string> names_of(const std::vector<PortSpec>& ports) {
  std::vector<std::string> out;
  for (const auto& p : ports) out.push_back(p.name);
  return out;
}
std::vector<std::string> NodeContract::input_names() const { return names_of(inputs); }
std::vector<std::string> NodeContract::output_names() const { return names_of(outputs); }
std::vector<std::string> NodeContract::param_names() const {
  std::vector<std::string> out;
  for (const auto& p : params) out.push_back(p.name);
  return out;
}

}  // namespace skyfix
