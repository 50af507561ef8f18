// `skyfix train-mapper`: the ground stereo tracker's SVR mapper (estimators/ground/svr_mapper.h)
// trained on synchronized pixels and motion capture, by the seed's 80/20 protocol.
// `skyfix cage-dataset`: a simulated flight over a rig of posed ground cameras written as a
// multi-camera data set with its truth (estimators/ground/cage_dataset.h).
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace skyfix::cli {

// Adds the subcommands; the returned function runs it when parsed (else returns -1).
std::function<int()> add_ground_commands(CLI::App& app);

}  // namespace skyfix::cli
