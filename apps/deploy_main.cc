// skyfix-deploy: a fixed deployment binary. Its plugins are linked in statically and registered
// at start; nothing is dlopen'ed, so what flies is exactly what was built and tested. Which
// plugins, and an optional embedded config, are chosen at configure time (docs/deploy.md).
#include "skyfix/apps/cli.h"
#include "skyfix/apps/deploy.h"

int main(int argc, char** argv) {
  skyfix::cli::Setup setup;
  setup.program = "skyfix-deploy";
  setup.static_plugins = skyfix::cli::deploy_plugins();
  setup.load_dynamic_plugins = false;
  const auto embedded = skyfix::cli::embedded_config();
  setup.embedded_config = embedded.text;
  setup.embedded_config_sha256 = embedded.sha256;
  setup.embedded_config_path = embedded.path;
  return skyfix::cli::run_cli(argc, argv, setup);
}
