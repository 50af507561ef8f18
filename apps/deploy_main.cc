// skyfix-deploy: a fixed deployment binary. The plugins it needs are linked in statically
// and registered at start; nothing is dlopen'ed, so what flies is exactly what was tested.
// Build your own by listing the _static plugin targets you need (see apps/CMakeLists.txt).
#include "skyfix/apps/cli.h"

extern "C" const skyfix_plugin* skyfix_plugin_io_v1();

int main(int argc, char** argv) {
  skyfix::cli::Setup setup;
  setup.program = "skyfix-deploy";
  setup.static_plugins = {skyfix_plugin_io_v1()};
  setup.load_dynamic_plugins = false;
  return skyfix::cli::run_cli(argc, argv, setup);
}
