// `skyfix eval --truth T.csv --est E.csv`: trajectory accuracy (estimators/evaluation), printed,
// written as JSON, and plotted as a PNG.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace skyfix::cli {

// Adds the subcommand; the returned function runs it when it was parsed (else returns -1).
std::function<int()> add_eval_command(CLI::App& app);
// `skyfix report --dataset D --fused F [--gnss G] [--vgps V]`: the GNSS-denied flight report
// (estimators/evaluation/flight_report.h); `make demo` ends with it.
std::function<int()> add_report_command(CLI::App& app);

}  // namespace skyfix::cli
