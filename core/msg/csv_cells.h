// Helpers for MessageTraits::csv_row implementations.
#pragma once

#include <string>
#include <vector>

#include "skyfix/core/msg/message.h"

namespace skyfix {

inline void push_cells(std::vector<std::string>& cells, std::initializer_list<double> values) {
  for (double v : values) cells.push_back(format_number(v));
}

}  // namespace skyfix
