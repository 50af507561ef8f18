// `skyfix bench CONFIG`: a features x matchers x filters x data sets matrix of map
// localization, and the rotation study, written as results.csv, results.md, results.json
// and PNG plots (scripts/plot_bench.py, python3-matplotlib). The config's sections are
// documented by `skyfix describe bench`; docs/user-guide.md, "Comparing matchers", shows one.
#pragma once

#include <CLI/CLI.hpp>

#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "skyfix/core/params/params.h"

namespace skyfix::cli {

// Adds the subcommand; the returned function runs it when it was parsed (else returns -1).
// `load_plugins(paths)` makes every node type known, searching `paths` (the config's [plugins]
// path) first: the stages may be any of them.
std::function<int()> add_bench_command(CLI::App& app,
                                       std::function<void(const std::vector<std::filesystem::path>&)> load_plugins);

// `skyfix validate CONFIG` of a bench config: every section, stage and data set checked as
// `skyfix bench` would, nothing loaded or run. An exit code.
int validate_bench(const std::string& config, const std::vector<std::string>& sets,
                   const std::function<void(const std::vector<std::filesystem::path>&)>& load_plugins);

// The config's fixed sections and their parameters (a data set's section is `dataset`).
std::vector<std::pair<std::string, std::vector<ParamSpec>>> bench_schema();

}  // namespace skyfix::cli
