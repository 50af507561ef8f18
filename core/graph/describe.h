// Human and Markdown descriptions of node types, from their contracts alone: `skyfix describe`
// and docs/plugins.md come from here, so documentation cannot drift from the code.
#pragma once

#include <string>
#include <vector>

#include "skyfix/core/graph/contract.h"

namespace skyfix {

// gst-inspect-like text: doc, library, inputs (type, policy), outputs, parameters.
std::string describe_text(const NodeContract& contract, const std::string& library);
// One Markdown section (### type) with tables for ports and parameters.
std::string describe_markdown(const NodeContract& contract, const std::string& library);
// A parameter table alone (Markdown), e.g. for the [executor] options.
std::string params_markdown(const std::vector<ParamSpec>& params);
std::string params_text(const std::vector<ParamSpec>& params);

}  // namespace skyfix
