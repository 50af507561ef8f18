// The node types of the map_localization plugin library, one factory per source file.
#pragma once

#include "skyfix/core/plugin/plugin_abi.h"

namespace skyfix::map_localization {

NodeType ground_scale_type();

}  // namespace skyfix::map_localization
