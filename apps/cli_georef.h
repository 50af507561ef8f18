// `skyfix georef CONFIG`: direct georeferencing of a photo folder (estimators/georef), and
// `skyfix helmert --from A --to B`: a 7-parameter transform between two point sets with its
// formal errors.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace skyfix::cli {

// Adds both subcommands; the returned function runs the one parsed (else returns -1).
std::function<int()> add_georef_commands(CLI::App& app);

}  // namespace skyfix::cli
