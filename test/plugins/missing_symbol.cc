// A library with an undefined symbol: dlopen(RTLD_NOW) must fail, and the error must say why.
#include "skyfix/core/plugin/plugin_abi.h"

extern "C" void skyfix_test_symbol_that_does_not_exist();

extern "C" SKYFIX_PLUGIN_EXPORT const skyfix_plugin* skyfix_plugin_v1() {
  skyfix_test_symbol_that_does_not_exist();
  return nullptr;
}
