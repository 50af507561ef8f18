// skyfix: the command line. Plugins are found at run time (see PluginLoader).
#include "skyfix/apps/cli.h"

int main(int argc, char** argv) { return skyfix::cli::run_cli(argc, argv, {}); }
