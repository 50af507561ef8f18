// A library built for a future ABI: the loader must refuse it by version, touching nothing else.
#include "skyfix/core/plugin/plugin_abi.h"

extern "C" SKYFIX_PLUGIN_EXPORT const skyfix_plugin* skyfix_plugin_v1() {
  static const skyfix_plugin p = {999u, SKYFIX_COMPILER_TAG, "99.0.0", "bad_abi", "0", "MIT", "wrong ABI", nullptr, 0};
  return &p;
}
