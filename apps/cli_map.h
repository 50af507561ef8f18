// Map commands of the skyfix CLI: `db build|prepare|info|query` (tile databases) and `queries`
// (rendered test frames with ground truth). Each adds its subcommand to the app and runs it.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace skyfix::cli {

// Adds the subcommands; the returned function runs whichever was parsed (or returns -1).
// `load_plugins` makes every node type known (db build --features runs any of them).
std::function<int()> add_map_commands(CLI::App& app, std::function<void()> load_plugins);

}  // namespace skyfix::cli
