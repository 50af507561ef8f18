#include "skyfix/core/graph/node.h"

#include "skyfix/core/base/strings.h"

namespace skyfix {

std::size_t InputSet::index(std::string_view port) const {
  const int i = contract_->input_index(port);
  if (i < 0)
    throw Error("node type '" + contract_->type + "' has no input '" + std::string(port) + "'" +
                did_you_mean(port, contract_->input_names()));
  return static_cast<std::size_t>(i);
}

std::size_t Outputs::index(std::string_view port) const {
  const int i = contract_->output_index(port);
  if (i < 0)
    throw Error("node type '" + contract_->type + "' has no output '" + std::string(port) + "'" +
                did_you_mean(port, contract_->output_names()));
  return static_cast<std::size_t>(i);
}

}  // namespace skyfix
