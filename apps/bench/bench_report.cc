#include "skyfix/apps/bench/bench_report.h"

#include <fmt/format.h>

#include <ctime>
#include <fstream>
#include <iostream>
#include <thread>

#include "skyfix/core/base/strings.h"

namespace skyfix::cli::bench {
namespace {

// scripts/plot_bench.py: $SKYFIX_PLOT_SCRIPT, installed beside this binary, or in the source
// tree this binary was built from.
fs::path plot_script() {
  if (const char* env = std::getenv("SKYFIX_PLOT_SCRIPT"); env && *env) return env;
  std::error_code ec;
  const fs::path exe = fs::canonical("/proc/self/exe", ec);
  std::vector<fs::path> tries;
  if (!ec) tries.push_back(exe.parent_path() / "../share/skyfix/scripts/plot_bench.py");
  tries.push_back(fs::path(SKYFIX_SOURCE_DIR) / "scripts/plot_bench.py");
  for (const fs::path& p : tries)
    if (fs::exists(p)) return fs::weakly_canonical(p);
  return {};
}

std::string python() {
  if (const char* env = std::getenv("SKYFIX_PYTHON"); env && *env) return env;
  return fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";  // Debian's, with python3-matplotlib
}

std::string shell_quote(const std::string& s) {
  std::string o = "'";
  for (char ch : s) o += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return o + "'";
}

std::string machine_line() {
  std::ifstream cpu("/proc/cpuinfo");
  std::string line, model = "unknown CPU";
  while (std::getline(cpu, line))
    if (line.rfind("model name", 0) == 0) {
      model = trim(line.substr(line.find(':') + 1));
      break;
    }
  return fmt::format("{}, {} logical CPUs", model, std::thread::hardware_concurrency());
}

}  // namespace

std::string write_report(const fs::path& out, const BenchConfig& c, const std::vector<CellResult>& cells,
                         const std::vector<RotationResult>& rot, const RunContext& run) {
  write_cells_csv(cells, out / "results.csv");
  write_rotation_csv(rot, out / "rotation.csv");
  const std::string json = bench_json(cells, rot);
  std::ofstream(out / "results.json") << json;
  std::ofstream md(out / "results.md");
  const auto& q = c.queries;
  std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%d", std::localtime(&now));
  md << "# skyfix bench " << run.config << "\n\n"
     << fmt::format("{}; {}; {} job{}, OpenCV threads {}; {:.0f} s in all.\n\n", date, machine_line(), run.jobs,
                    run.jobs == 1 ? "" : "s", run.jobs > 1 ? 1 : run.cv_threads, run.wall_s)
     << fmt::format("Queries: {} frames of {} px per data set (seed {}), heading {:g}-{:g}°, scale {:g}-{:g}, "
                    "tilt {:g}°; map tiles {} px at {:g} overlap, {} features per tile, {} per frame; localized "
                    "within {:g} m; global search, no prior.\n\n",
                    q.count, q.size_px, q.seed, q.yaw_min_deg, q.yaw_max_deg, q.scale_min, q.scale_max, q.tilt_deg,
                    c.map.tile_px, c.map.overlap, c.map.map_features, c.map.query_features, c.bench.radius_m);
  for (const auto& [name, l] : *run.loaded)
    if (l.photos)
      md << fmt::format("Photos: data set '{}', {} (truth {}, localized within {:g} m), through {} with each cell's "
                        "feature stage, matcher and filter, global search; fixes per cell in fixes/. The naive "
                        "approach and the rotation study take rendered frames only.\n\n",
                        name, l.photos->section.images.string(), l.photos->section.truth.string(), l.radius_m,
                        l.photos->section.pipeline.empty() ? "configs/vgps.toml" : l.photos->section.pipeline.string());
  for (const auto& s : run.skipped) md << "Skipped: data set '" << s << "' (a file is missing).\n\n";
  md << cells_markdown(cells, c.bench.metrics);
  if (!rot.empty())
    md << fmt::format("## Rotation\n\n{} places per angle, {} features per frame, ratio {:g}, correct within "
                      "{:g} px.\n\n",
                      c.rotation.count, c.rotation.n_features, c.rotation.ratio, c.rotation.threshold_px)
       << rotation_markdown(rot);
  return json;
}

void write_partial(const fs::path& out, const std::vector<CellResult>& cells) {
  std::vector<CellResult> finished;
  for (const auto& cell : cells)
    if (!cell.dataset.empty()) finished.push_back(cell);
  if (finished.empty()) return;
  write_cells_csv(finished, out / "results.partial.csv");
  std::cerr << fmt::format("skyfix bench: {} of {} cells finished, written to {}\n", finished.size(), cells.size(),
                           (out / "results.partial.csv").string());
}

std::vector<std::string> write_plots(const fs::path& out, bool quiet) {
  std::vector<std::string> plots;
  const fs::path script = plot_script();
  if (script.empty()) {
    std::cerr << "skyfix bench: warning: scripts/plot_bench.py not found (set SKYFIX_PLOT_SCRIPT); no plots\n";
    return plots;
  }
  const std::string cmd = shell_quote(python()) + " " + shell_quote(script.string()) + " " + shell_quote(out.string()) +
                          (quiet ? " >/dev/null" : " >&2");
  if (std::system(cmd.c_str()) != 0) {
    std::cerr << "skyfix bench: warning: the plots failed (" << cmd
              << "); the tables are written. Debian: apt-get install python3-matplotlib\n";
    return plots;
  }
  for (const char* p : {"rate", "error", "time", "inlier_ratio", "rotation"})
    if (fs::exists(out / "plots" / (std::string(p) + ".png"))) plots.push_back((out / "plots" / p).string() + ".png");
  return plots;
}

}  // namespace skyfix::cli::bench
