// The skyfix command line, as a library: the dynamic `skyfix` binary and fixed deployment
// binaries (plugins linked in statically, no dlopen) share it.
//
// Exit codes:
//   0    success
//   1    the run failed (a node threw, a file could not be read or written)
//   2    usage error, or an invalid config (every problem printed as file:line:col: error: ...)
//   130  stopped by Ctrl-C (after a clean shutdown: every node closed, outputs flushed)
#pragma once

#include <string>
#include <vector>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/plugin/plugin_abi.h"

namespace skyfix::cli {

struct Setup {
  const char* program = "skyfix";
  std::vector<const skyfix_plugin*> static_plugins;  // registered before anything else
  bool load_dynamic_plugins = true;                  // false: a fixed deployment binary
  // A config built into the binary (skyfix-deploy, -DSKYFIX_DEPLOY_CONFIG): `run` and `validate`
  // with no file use it. Empty: none.
  std::string embedded_config, embedded_config_sha256, embedded_config_path;
};

int run_cli(int argc, char** argv, const Setup& setup);

// A config that ships with skyfix (`name` under configs/): beside the working directory, in
// the source tree of this build, or installed. Empty when none is found.
std::string shipped_config(const std::string& name);

enum ExitCode { kOk = 0, kRunFailed = 1, kInvalid = 2, kInterrupted = 130 };

// Prints every diagnostic in `d` (file:line:col, in order) on stderr and, when there are
// errors, "FILE: N errors" after them. True when there were none.
bool print_diagnostics(const std::string& file, const Diagnostics& d);

}  // namespace skyfix::cli
