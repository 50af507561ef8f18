// What a skyfix-deploy binary carries: its statically linked plugins and, optionally, one
// embedded pipeline config. Both are generated at configure time (apps/CMakeLists.txt:
// SKYFIX_DEPLOY_PLUGINS, SKYFIX_DEPLOY_CONFIG); docs/deploy.md.
#pragma once

#include <string>
#include <vector>

#include "skyfix/core/plugin/plugin_abi.h"

namespace skyfix::cli {

struct EmbeddedConfig {
  std::string text;    // the config file's bytes; empty: none embedded
  std::string sha256;  // of those bytes, lowercase hex (as sha256sum prints it)
  std::string path;    // where it was read at build time: relative paths and includes resolve from its folder
};

std::vector<const skyfix_plugin*> deploy_plugins();
EmbeddedConfig embedded_config();

}  // namespace skyfix::cli
