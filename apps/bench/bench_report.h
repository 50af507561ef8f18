// The bench's report: results.csv, rotation.csv, results.json and results.md in the output
// folder, the PNG plots (scripts/plot_bench.py, python3-matplotlib), and what a run that
// failed or was stopped keeps (results.partial.csv).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "skyfix/apps/bench/bench_cells.h"

namespace skyfix::cli::bench {

// What results.md says of the run besides its cells.
struct RunContext {
  std::string config;  // the bench file, as given
  int jobs = 1, cv_threads = 1;
  double wall_s = 0;
  const std::map<std::string, LoadedDataset>* loaded = nullptr;
  std::vector<std::string> skipped;  // data sets with a missing file
};

// Writes the tables; returns the JSON (also results.json).
std::string write_report(const fs::path& out, const BenchConfig& c, const std::vector<CellResult>& cells,
                         const std::vector<RotationResult>& rotation, const RunContext& run);
// The finished cells of a run that did not finish, in results.partial.csv (said on stderr).
void write_partial(const fs::path& out, const std::vector<CellResult>& cells);
// The plots, by scripts/plot_bench.py; the PNGs written (a warning and none when it fails).
std::vector<std::string> write_plots(const fs::path& out, bool quiet);

}  // namespace skyfix::cli::bench
