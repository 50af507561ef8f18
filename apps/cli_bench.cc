// `skyfix bench`: the command, its steps in order (config, data sets, cells, report). The
// config is apps/bench/bench_config.h, the cells bench_cells.h, the report bench_report.h.
#include "skyfix/apps/cli_bench.h"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <iostream>
#include <mutex>
#include <optional>

#include "skyfix/apps/bench/bench_config.h"
#include "skyfix/apps/bench/bench_cells.h"
#include "skyfix/apps/bench/bench_report.h"
#include "skyfix/apps/cli.h"
#include "skyfix/core/base/log.h"

namespace skyfix::cli {
namespace {

using namespace bench;

struct BenchArgs {
  std::string config, output;
  std::vector<std::string> sets;
  int jobs = 0;
  bool quiet = false, json = false, no_plots = false;
};

extern "C" void on_bench_sigint(int) {
  if (g_bench_stop.exchange(true)) _exit(kInterrupted);  // second Ctrl-C: leave now
  const char msg[] = "\nskyfix bench: stopping after the running cells (Ctrl-C again to quit at once)\n";
  ssize_t r = write(STDERR_FILENO, msg, sizeof msg - 1);
  (void)r;
}

// The data sets the matrix and the rotation study name, loaded (worlds generated) one after
// another; an optional one with a missing file is skipped with a warning.
struct LoadedSets {
  std::map<std::string, LoadedDataset> loaded;
  std::vector<std::string> skipped;
};
LoadedSets load_datasets(const BenchConfig& c, const std::function<void(const std::string&)>& say) {
  LoadedSets s;
  for (const auto& [name, ds] : c.datasets) {
    if (const std::string m = missing_file(ds); !m.empty()) {
      const std::string msg = fmt::format("data set '{}': {} not found", name, m);
      if (!ds.optional)
        throw Error(msg + " (fix the path, or --set " + name + ".map=PATH, or mark the data set optional = true)");
      std::cerr << "skyfix bench: warning: " << msg << "; skipped (point it elsewhere with --set " << name
                << ".map=PATH)\n";
      s.skipped.push_back(name);
      continue;
    }
    say(fmt::format("bench: data set '{}': {}", name,
                    !ds.images.empty() ? "reading the truth of its photos"
                    : ds.world.empty() ? "loading the map"
                                       : "generating the world"));
    s.loaded.emplace(name, load_dataset(name, ds, c.queries, c.bench.radius_m));
  }
  return s;
}

// Photo cells run pipelines, whose own progress lines (info) would drown the bench's: warnings
// and errors only while this lives, unless a more verbose level was asked for (--log-level debug).
class QuietPipelines {
 public:
  explicit QuietPipelines(const std::map<std::string, LoadedDataset>& loaded) {
    for (const auto& [name, l] : loaded)
      if (l.photos && logger().level() == spdlog::level::info) {
        logger().set_level(spdlog::level::warn);
        on_ = true;
      }
  }
  ~QuietPipelines() {
    if (on_) logger().set_level(spdlog::level::info);
  }
  QuietPipelines(const QuietPipelines&) = delete;
  QuietPipelines& operator=(const QuietPipelines&) = delete;

 private:
  bool on_ = false;
};

// Ctrl-C and SIGTERM stop the cells (on_bench_sigint) while this lives.
struct StopOnSignal {
  StopOnSignal() {
    g_bench_stop = false;
    std::signal(SIGINT, on_bench_sigint);
    std::signal(SIGTERM, on_bench_sigint);
  }
  ~StopOnSignal() {
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
  }
};

// The config read and checked, its plugins loaded first (its stages may be theirs); nothing
// when it has errors (printed).
std::optional<BenchConfig> checked_bench(const std::string& config, const std::vector<std::string>& sets,
                                         const std::function<void(const std::vector<fs::path>&)>& load_plugins) {
  load_plugins(bench_plugin_paths(config));
  Diagnostics d;
  BenchConfig c = load_bench(config, sets, d);
  if (!print_diagnostics(config, d)) return std::nullopt;
  return c;
}

int run_bench(const BenchArgs& a, const std::function<void(const std::vector<fs::path>&)>& load_plugins) {
  const std::optional<BenchConfig> checked = checked_bench(a.config, a.sets, load_plugins);
  if (!checked) return kInvalid;
  const BenchConfig& c = *checked;
  const int jobs = a.jobs > 0 ? a.jobs : c.bench.jobs;
  const fs::path out = a.output.empty() ? c.bench.output : fs::path(a.output);
  std::mutex say_mu;
  const std::function<void(const std::string&)> say = [&](const std::string& s) {
    if (a.quiet) return;
    std::lock_guard<std::mutex> lock(say_mu);
    std::cerr << s << "\n";
  };
  const auto t_start = std::chrono::steady_clock::now();
  try {
    fs::create_directories(out);
    const LoadedSets sets = load_datasets(c, say);
    const QuietPipelines quiet(sets.loaded);
    const CellPlan plan = plan_cells(c, sets.loaded);
    const int cv_threads = cv::getNumThreads();
    CellRun run;
    {
      const StopOnSignal stop;
      run = run_cells(plan, c, out, jobs, say);
    }
    if (run.failed || g_bench_stop) {
      // Keep what finished: a long run's cells are not lost to one failing cell, or to Ctrl-C.
      write_partial(out, run.cells);
      if (run.failed) throw Error(run.error);
      std::cerr << "skyfix bench: stopped (Ctrl-C)\n";
      return kInterrupted;
    }
    std::vector<RotationResult> rot;
    for (auto& r : run.rotation) rot.insert(rot.end(), r.begin(), r.end());
    const RunContext context{a.config, jobs, cv_threads,
                             std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count(),
                             &sets.loaded, sets.skipped};
    const std::string json = write_report(out, c, run.cells, rot, context);
    const std::vector<std::string> plots =
        c.bench.plots && !a.no_plots ? write_plots(out, a.quiet) : std::vector<std::string>{};
    if (a.json)
      std::cout << json;
    else if (!a.quiet)
      std::cerr << fmt::format("bench: {} cells, {} rotation rows in {:.0f} s; wrote {}/results.csv, results.md, "
                               "results.json, rotation.csv{}\n",
                               run.cells.size(), rot.size(), context.wall_s, out.string(),
                               plots.empty() ? "" : " and plots/*.png");
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "skyfix bench: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

}  // namespace

int validate_bench(const std::string& config, const std::vector<std::string>& sets,
                   const std::function<void(const std::vector<fs::path>&)>& load_plugins) {
  const std::optional<bench::BenchConfig> c = checked_bench(config, sets, load_plugins);
  if (!c) return kInvalid;
  std::cout << fmt::format("{}: ok (bench, {} data set{})\n", config, c->datasets.size(),
                           c->datasets.size() == 1 ? "" : "s");
  return kOk;
}

std::vector<std::pair<std::string, std::vector<ParamSpec>>> bench_schema() {
  return {{"bench", Schema<BenchSection>::get().specs()},
          {"plugins", Schema<PluginsSection>::get().specs()},
          {"matrix", Schema<MatrixSection>::get().specs()},
          {"queries", Schema<sim::QueryOptions>::get().specs()},
          {"map", Schema<BenchMapOptions>::get().specs()},
          {"tile_matcher", Schema<TileMatcherSection>::get().specs()},
          {"rotation", Schema<RotationSection>::get().specs()},
          {"dataset", Schema<DatasetSection>::get().specs()}};
}

std::function<int()> add_bench_command(CLI::App& app,
                                       std::function<void(const std::vector<std::filesystem::path>&)> load_plugins) {
  auto a = std::make_shared<BenchArgs>();
  auto* bench = app.add_subcommand("bench", "compare features, matchers and filters on data sets: tables and plots");
  bench->add_option("config", a->config, "bench TOML file (see `skyfix describe bench`, configs/bench/)")->required();
  bench->add_option("--set", a->sets, "override a setting: section.key=value (repeatable)");
  bench->add_option("-j,--jobs", a->jobs, "cells in parallel (default: [bench] jobs)")->check(CLI::Range(1, 256));
  bench->add_option("-o,--output", a->output, "output folder (default: [bench] output)");
  bench->add_flag("-q,--quiet", a->quiet, "no progress or summary (warnings and errors still)");
  bench->add_flag("--json", a->json, "print the results as JSON on stdout (also written as results.json)");
  bench->add_flag("--no-plots", a->no_plots, "skip the PNG plots");
  bench->fallthrough();
  return [bench, a, load_plugins]() { return *bench ? run_bench(*a, load_plugins) : -1; };
}

}  // namespace skyfix::cli
