// `skyfix train-mapper`: the ground stereo tracker's SVR mapper (estimators/ground/svr_mapper.h)
// trained on synchronized pixels and motion capture, by the seed's 80/20 protocol.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace skyfix::cli {

// Adds the subcommand; the returned function runs it when parsed (else returns -1).
std::function<int()> add_ground_commands(CLI::App& app);

}  // namespace skyfix::cli
