#include "skyfix/apps/cli.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <unistd.h>

#include "skyfix/core/base/log.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/core/config/config.h"
#include "skyfix/core/config/config_kind.h"
#include "skyfix/core/graph/describe.h"
#include "skyfix/core/graph/executor.h"
#include "skyfix/core/graph/file_checks.h"
#include "skyfix/core/graph/graph.h"
#include "skyfix/core/plugin/plugin_loader.h"
#include "skyfix/sensors/io/link_auth.h"
#include "skyfix/sensors/sim/simulator.h"
#include "skyfix/apps/cli_bench.h"
#include "skyfix/apps/cli_eval.h"
#include "skyfix/apps/cli_swarm.h"
#include "skyfix/apps/cli_validate.h"
#include "skyfix/apps/cli_georef.h"
#include "skyfix/apps/cli_ground.h"
#include "skyfix/estimators/georef/georef_job.h"
#include "skyfix/estimators/localization/reference_views.h"
#include "skyfix/apps/cli_map.h"
#include "skyfix/apps/progress.h"

namespace skyfix::cli {

bool print_diagnostics(const std::string& file, const Diagnostics& d) {
  if (!d.items().empty()) std::cerr << d.str();
  if (!d.has_errors()) return true;
  std::cerr << fmt::format("{}: {} error{}\n", file, d.error_count(), d.error_count() == 1 ? "" : "s");
  return false;
}

namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_sigint(int) {
  if (g_stop.exchange(true)) _exit(kInterrupted);  // second Ctrl-C: leave now
  const char msg[] = "\nskyfix: stopping (Ctrl-C again to quit at once)\n";
  ssize_t r = write(STDERR_FILENO, msg, sizeof msg - 1);
  (void)r;
}

void print(const Diagnostics& d) {
  if (!d.items().empty()) std::cerr << d.str();
}

class Session {
 public:
  explicit Session(const Setup& setup) : setup_(setup) {}

  // Loads static plugins, then (unless disabled) every library in the search path.
  // Library problems are warnings here: they become errors only when a missing type is used.
  void load_plugins(const std::vector<std::filesystem::path>& config_paths) {
    if (loaded_) return;
    loaded_ = true;
    Diagnostics d;
    for (const auto* p : setup_.static_plugins) loader_.register_static(p, d);
    if (setup_.load_dynamic_plugins) loader_.load_all(config_paths, d);
    for (const auto& item : d.items()) std::cerr << item.where.str() << ": warning: " << item.message << "\n";
  }

  // Config → validated graph; prints every diagnostic; nullptr on errors. `check_files`: also
  // the files the parameters name (file_checks.h), in the same pass.
  // The embedded config (Setup::embedded_config) when `file` is kEmbedded.
  // `extra`: nodes added to the graph after the overrides (`run --record`, `--foxglove`).
  std::unique_ptr<Graph> load_graph(const std::string& file, const std::vector<std::string>& sets,
                                    bool check_files = false, const std::vector<NodeSpec>& extra = {}) {
    Diagnostics d;
    GraphSpec spec = file == kEmbedded ? parse_config(setup_.embedded_config, embedded_name(),
                                                      std::filesystem::path(setup_.embedded_config_path).parent_path(), d)
                                       : load_config(file, d);
    apply_overrides(spec, sets, d);
    for (const auto& n : extra) {
      if (spec.find(n.name)) {
        d.error(n.where, "the graph already has a node named '" + n.name + "'; rename it to use " + n.where.file);
        continue;
      }
      spec.nodes.push_back(n);
    }
    load_plugins(spec.plugin_paths);
    auto graph = Graph::build(spec, NodeRegistry::global(), d,
                              [this](std::string_view t) { return loader_.unknown_type_message(t); });
    if (check_files) {
      check_graph_files(spec, NodeRegistry::global(), d);
      if (d.has_errors()) graph.reset();
    }
    print_diagnostics(display_name(file), d);
    return graph;
  }

  static constexpr const char* kEmbedded = "\x01embedded";
  std::string embedded_name() const { return "embedded:" + setup_.embedded_config_path; }
  std::string display_name(const std::string& file) const { return file == kEmbedded ? embedded_name() : file; }

  // --expect-sha256: each config's bytes must hash to its pin (one pin per config, in order).
  // Prints why not and returns false: a changed config is refused before anything runs.
  bool check_pins(const std::vector<std::string>& files, const std::vector<std::string>& pins) const {
    if (pins.empty()) return true;
    if (pins.size() != files.size()) {
      std::cerr << fmt::format("{}: --expect-sha256 was given {} time{} for {} config{}: give one hash per config, in "
                               "the same order\n",
                               setup_.program, pins.size(), pins.size() == 1 ? "" : "s", files.size(),
                               files.size() == 1 ? "" : "s");
      return false;
    }
    bool ok = true;
    for (std::size_t i = 0; i < files.size(); ++i) {
      std::string actual;
      if (files[i] == kEmbedded) {
        actual = setup_.embedded_config_sha256;
      } else {
        std::ifstream in(files[i], std::ios::binary);
        if (!in) {
          std::cerr << fmt::format("{}: error: cannot read {} to check its SHA-256\n", setup_.program, files[i]);
          ok = false;
          continue;
        }
        actual = sha256_hex(std::string(std::istreambuf_iterator<char>(in), {}));
      }
      const std::string want = to_lower(pins[i]);
      if (actual != want) {
        std::cerr << fmt::format("{}: error: {} has SHA-256 {}, not the expected {}: the config changed, so it is "
                                 "refused (check what changed; pin the new hash with `sha256sum {}`)\n",
                                 setup_.program, display_name(files[i]), actual, want, display_name(files[i]));
        ok = false;
      }
    }
    return ok;
  }

  const PluginLoader& loader() const { return loader_; }

 private:
  const Setup& setup_;
  PluginLoader loader_;
  bool loaded_ = false;
};

// What `run --record` and `--foxglove` add to a graph: recorder nodes (docs/foxglove.md).
struct LiveOptions {
  std::string record;                      // an MCAP file; "" none
  std::vector<std::string> record_ports;  // none: every port
  int foxglove_port = -1;                 // -1: no server
};

// A recorder node for graph `i` of a run: graph i > 0 records to "<stem>.<i>.mcap", serves on port + i.
std::vector<NodeSpec> live_nodes(const LiveOptions& o, std::size_t i) {
  std::vector<NodeSpec> out;
  auto node = [&](const std::string& name, const std::string& type, const std::string& flag) {
    NodeSpec n;
    n.name = name;
    n.type = type;
    n.where = SourceLocation{flag, 0, 0};
    n.type_where = n.where;
    n.base_dir = std::filesystem::current_path();
    if (!o.record_ports.empty()) n.params["ports"] = {o.record_ports, n.where, n.base_dir};
    return n;
  };
  if (!o.record.empty()) {
    std::filesystem::path p(o.record);
    if (i > 0) p = p.parent_path() / (p.stem().string() + "." + std::to_string(i) + p.extension().string());
    NodeSpec n = node("record", "mcap_sink", "--record");
    n.params["path"] = {p.string(), n.where, n.base_dir};
    out.push_back(std::move(n));
  }
  if (o.foxglove_port >= 0) {
    NodeSpec n = node("foxglove", "foxglove_server", "--foxglove");
    n.params["port"] = {std::int64_t(o.foxglove_port == 0 ? 0 : o.foxglove_port + static_cast<int>(i)), n.where,
                        n.base_dir};
    out.push_back(std::move(n));
  }
  return out;
}

int cmd_run(Session& s, const std::vector<std::string>& configs, const std::vector<std::string>& sets, bool stats,
            const std::string& trace, const std::vector<std::string>& pins, const LiveOptions& live) {
  if (!s.check_pins(configs, pins)) return kInvalid;
  std::vector<std::unique_ptr<Graph>> graphs;
  bool valid = true;
  for (const auto& c : configs) {
    graphs.push_back(s.load_graph(c, sets, false, live_nodes(live, graphs.size())));
    valid &= graphs.back() != nullptr;
  }
  if (!valid) return kInvalid;
  std::signal(SIGINT, on_sigint);
  std::signal(SIGTERM, on_sigint);
  RunOptions opt;
  opt.measure_latency = stats;
  opt.trace_path = trace;
  opt.stop = &g_stop;
  try {
    std::vector<const Graph*> all;
    for (const auto& g : graphs) all.push_back(g.get());
    const std::vector<RunStats> results = run_graphs(all, opt);
    bool stopped = false;
    std::uint64_t drops = 0;
    for (std::size_t i = 0; i < results.size(); ++i) {
      if (stats) std::cout << (results.size() > 1 ? "== " + configs[i] + "\n" : "") << results[i].table();
      stopped |= results[i].stopped;
      drops += results[i].total_drops();
    }
    if (!trace.empty()) SKYFIX_LOG_INFO("trace written to {} (open in chrome://tracing or ui.perfetto.dev)", trace);
    if (drops > 0 && !stats) SKYFIX_LOG_WARN("{} packets were dropped; run with --stats for the reasons", drops);
    return stopped ? kInterrupted : kOk;
  } catch (const std::exception& e) {
    std::cerr << "skyfix: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

int cmd_validate(Session& s, const std::string& config, const std::vector<std::string>& sets,
                 const std::vector<std::string>& pins) {
  if (!s.check_pins({config}, pins)) return kInvalid;
  if (config != Session::kEmbedded) {
    Diagnostics kd;
    const std::string kind = config_kind_of(config, kd);
    if (kd.has_errors()) {
      print(kd);
      return kInvalid;
    }
    if (kind != "pipeline")
      return validate_job_config(kind, config, sets, [&](const std::vector<std::filesystem::path>& paths) {
        s.load_plugins(paths);
      });
  }
  auto graph = s.load_graph(config, sets, /*check_files=*/true);
  if (!graph) return kInvalid;
  std::cout << fmt::format("{}: ok ({} nodes, executor {})\n", s.display_name(config), graph->nodes().size(),
                           graph->executor().type);
  return kOk;
}

int cmd_plugins(Session& s) {
  s.load_plugins({});
  for (const auto* e : NodeRegistry::global().entries())
    std::cout << fmt::format("{:<20} {:<16} {}\n", e->type.contract.type, e->library, e->type.contract.doc);
  return kOk;
}

int cmd_describe(Session& s, const std::string& type, bool all, bool markdown, bool messages) {
  s.load_plugins({});
  const auto& reg = NodeRegistry::global();
  if (messages) {
    for (const auto* t : registered_message_types()) {
      std::vector<std::string> cols;
      if (t->csv_header) t->csv_header(cols);
      std::cout << fmt::format("{:<14} {}{}{}\n", t->name, t->doc, t->interpolate ? " [interpolable]" : "",
                               t->csv_row ? " [tabular]" : "");
    }
    return kOk;
  }
  if (all) {
    if (markdown) {
      std::cout << "# Node types and parameters\n\n"
                   "Generated by `skyfix describe --all --markdown` from the plugins' own contracts; do not edit.\n\n"
                   "## Executor (`[executor]` table)\n\n"
                << params_markdown(Schema<ExecutorOptions>::get().specs())
                << "\n## Keys of every `[[node]]` table\n\n"
                   "| key | what |\n|---|---|\n"
                   "| `name` | the node's name (letters, digits, `_`, `-`), unique in the graph |\n"
                   "| `type` | its node type (below; `skyfix plugins` lists the loaded ones) |\n"
                   "| `inputs` | `{ port = \"node.port\" }`: where each input comes from |\n"
                   "| `back_edges` | input ports that close a loop (feedback ports; docs/architecture.md) |\n"
                   "| `sync_tolerance_s` | sync inputs pair packets up to this far apart, 0–3600 s (default 0: equal "
                   "timestamps) |\n"
                   "| `on_bad_input` | `\"skip\"` or `\"fail\"`: what a record this node cannot use does (default: "
                   "`[executor] on_bad_input`; docs/reliability.md) |\n"
                << "\n## Node types\n\n";
      for (const auto* e : reg.entries()) std::cout << describe_markdown(e->type.contract, e->library);
    } else {
      for (const auto* e : reg.entries()) std::cout << describe_text(e->type.contract, e->library) << "\n";
    }
    return kOk;
  }
  if (type.empty()) {
    std::cerr << "skyfix describe: name a node type (or `executor`), or pass --all; `skyfix plugins` lists them\n";
    return kInvalid;
  }
  if (type == "simulate" || type == "bench" || type == "georef" || type == "db-prepare" || type == "swarm") {
    for (const auto& [section, specs] : type == "bench"        ? bench_schema()
                                        : type == "swarm"      ? swarm_schema()
                                        : type == "georef"     ? georef_schema()
                                        : type == "db-prepare" ? db_prepare_schema()
                                                               : sim::simulation_schema())
      std::cout << (markdown ? "#### `[" + section + "]`\n\n" + params_markdown(specs) + "\n"
                             : "[" + section + "]\n" + params_text(specs) + "\n");
    return kOk;
  }
  if (type == "executor") {
    std::cout << (markdown ? params_markdown(Schema<ExecutorOptions>::get().specs())
                           : "executor ([executor] table)\n\nParameters:\n" +
                                 params_text(Schema<ExecutorOptions>::get().specs()));
    return kOk;
  }
  const auto* e = reg.find(type);
  if (!e) {
    std::cerr << "skyfix describe: " << s.loader().unknown_type_message(type) << "\n";
    return kInvalid;
  }
  std::cout << (markdown ? describe_markdown(e->type.contract, e->library) : describe_text(e->type.contract, e->library));
  return kOk;
}

int cmd_simulate(const std::string& config, const std::vector<std::string>& sets, bool quiet) {
  Diagnostics d;
  sim::SimulationOptions o = sim::load_simulation(config, sets, d);
  print(d);
  if (d.has_errors()) return kInvalid;
  try {
    Progress progress("simulate: frames", quiet);
    const auto t0 = std::chrono::steady_clock::now();
    const sim::SimulationSummary s = sim::simulate(o, std::ref(progress));
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!quiet)
      std::cerr << fmt::format("simulate: wrote {} ({} frames, {} IMU samples, {} GNSS fixes, {:.0f} s of flight, "
                               "{:.0f} m) in {:.1f} s\n",
                               s.dataset.string(), s.frames, s.imu_samples, s.gnss_fixes, s.duration_s, s.distance_m,
                               wall);
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "skyfix simulate: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

struct LocateArgs {
  std::string map, images, out, config, draw, dem;
  std::vector<std::string> sets;
  bool stats = false;
};

int cmd_locate(Session& s, const LocateArgs& a) {
  const std::string config = a.config.empty() ? shipped_config("vgps.toml") : a.config;
  if (config.empty()) {
    std::cerr << "skyfix locate: cannot find configs/vgps.toml; pass --config\n";
    return kInvalid;
  }
  std::vector<std::string> sets{"camera.path=" + a.images, "map.path=" + a.map, "fixes.path=" + a.out};
  // The default pipeline brings frames to the map's scale (ground_scale "scale"); a pipeline of
  // one's own may have no such node.
  if (a.config.empty()) sets.push_back("scale.map=" + a.map);
  if (!a.draw.empty()) sets.push_back("map.draw_dir=" + a.draw);
  if (!a.dem.empty()) sets.push_back("map.dem=" + a.dem);
  sets.insert(sets.end(), a.sets.begin(), a.sets.end());
  const int rc = cmd_run(s, {config}, sets, a.stats, "", {}, {});
  if (rc != kOk) return rc;
  // Summary from the fixes file: the status column.
  std::ifstream in(a.out);
  std::string line;
  int ok = 0, rejected = 0, lost = 0;
  std::getline(in, line);
  while (std::getline(in, line)) {
    if (line.find(",ok,") != std::string::npos) ++ok;
    else if (line.find(",rejected,") != std::string::npos) ++rejected;
    else if (line.find(",lost,") != std::string::npos) ++lost;
  }
  std::cerr << fmt::format("locate: wrote {} ({} frames: {} ok, {} rejected, {} lost)\n", a.out, ok + rejected + lost,
                           ok, rejected, lost);
  return kOk;
}

int cmd_graph(Session& s, const std::string& config, const std::vector<std::string>& sets, const std::string& out) {
  auto graph = s.load_graph(config, sets);
  if (!graph) return kInvalid;
  if (out.empty()) {
    std::cout << graph->to_dot();
  } else {
    std::ofstream f(out);
    if (!f) {
      std::cerr << "skyfix graph: cannot write '" << out << "'\n";
      return kRunFailed;
    }
    f << graph->to_dot();
  }
  return kOk;
}

}  // namespace

std::string shipped_config(const std::string& name) {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::canonical("/proc/self/exe", ec);
  std::vector<std::filesystem::path> tries{std::filesystem::path("configs") / name};
  if (!ec) {
    tries.push_back(exe.parent_path() / "../../configs" / name);        // build/bin -> source tree
    tries.push_back(exe.parent_path() / "../share/skyfix/configs" / name);  // installed
  }
  for (const auto& t : tries)
    if (std::filesystem::exists(t)) return std::filesystem::weakly_canonical(t).string();
  return "";
}

int run_cli(int argc, char** argv, const Setup& setup) {
  CLI::App app{"skyfix: where is the drone when GNSS is jammed, blocked or wrong.\n"
               "Pipelines are TOML files wiring plugins together; see docs/user-guide.md.",
               setup.program};
  app.footer(
      "Exit codes: 0 success; 1 the run failed; 2 usage error or invalid config; 130 stopped by Ctrl-C.\n"
      "Environment: SKYFIX_PLUGIN_PATH (colon-separated plugin directories), SKYFIX_LOG_LEVEL.");
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")->capture_default_str();

  std::string config, trace, type, out;
  std::vector<std::string> sets, configs;
  bool stats = false, all = false, markdown = false, messages = false;

  const bool embedded = !setup.embedded_config.empty();
  std::vector<std::string> pins;
  auto* run = app.add_subcommand("run", "run a pipeline to the end of its data (Ctrl-C stops it cleanly)");
  auto* run_configs = run->add_option(
      "config", configs,
      embedded ? "pipeline TOML file (none: the config built into this binary, from " + setup.embedded_config_path + ")"
               : "pipeline TOML file; several run together, one thread each, joined by link nodes (udp_sink/udp_source)");
  if (!embedded) run_configs->required();
  run->add_option("--expect-sha256", pins,
                  "refuse to run (exit 2) unless the config's bytes have this SHA-256 (as sha256sum prints it); "
                  "one per config, in order");
  run->add_option("--set", sets, "override a parameter: node.param=value (repeatable)");
  run->add_flag("--stats", stats, "print per-node counts, drops and latency percentiles at the end");
  run->add_option("--trace", trace, "write a Chrome trace (JSON) of every node call to this file");
  LiveOptions live;
  run->add_option("--record", live.record,
                  "record every port (or --record-ports) to this MCAP file for Foxglove (an mcap_sink node; docs/foxglove.md)");
  run->add_option("--record-ports", live.record_ports,
                  "the ports --record and --foxglove take: NODE.PORT or NODE (repeatable, or comma-separated)")
      ->delimiter(',');
  run->add_option("--foxglove", live.foxglove_port,
                  "serve the run live to Foxglove on ws://127.0.0.1:PORT (a foxglove_server node; 0: any free port)");

  auto* validate = app.add_subcommand(
      "validate", "check a config without running it: a pipeline and the files it names, or any kind of job config (its `kind`) with its command's checks; exit 2 with every error");
  auto* validate_config = validate->add_option("config", config, embedded ? "pipeline TOML file (none: the embedded config)"
                                                                           : "pipeline TOML file");
  if (!embedded) validate_config->required();
  validate->add_option("--set", sets, "override a parameter: node.param=value (repeatable)");
  validate->add_option("--expect-sha256", pins, "exit 2 unless the config's bytes have this SHA-256");

  auto* plugins = app.add_subcommand("plugins", "list node types: name, library, one-line doc");

  auto* describe = app.add_subcommand("describe", "show a node type's ports and parameters (as gst-inspect)");
  describe->add_option("type", type, "node type, or `executor`, `simulate`, `bench`, `georef`, `db-prepare` or `swarm` (their config sections)");
  describe->add_flag("--all", all, "every node type");
  describe->add_flag("--markdown", markdown, "Markdown (docs/plugins.md is `describe --all --markdown`)");
  describe->add_flag("--messages", messages, "list message types instead");

  auto* graph = app.add_subcommand("graph", "print the pipeline as Graphviz DOT");
  graph->add_option("config", config, "pipeline TOML file")->required();
  graph->add_option("--set", sets, "override a parameter: node.param=value (repeatable)");
  graph->add_option("-o,--output", out, "write to this file instead of stdout");

  bool quiet = false;
  auto* simulate = app.add_subcommand("simulate", "simulate a flight over a world and write a dataset folder");
  simulate->add_option("config", config, "simulation TOML file (see `skyfix describe simulate`)")->required();
  simulate->add_option("--set", sets, "override a setting: section.key=value (repeatable)");
  simulate->add_flag("-q,--quiet", quiet, "no progress or summary");

  LocateArgs loc;
  auto* locate = app.add_subcommand("locate", "localize a folder of images on a map (runs configs/vgps.toml)");
  locate->add_option("--map", loc.map, "tile database (skyfix db build) or map raster")->required();
  locate->add_option("--images", loc.images, "folder of frames")->required();
  locate->add_option("--out", loc.out, "fixes CSV to write")->required();
  locate->add_option("--config", loc.config, "pipeline to run (default: configs/vgps.toml); needs nodes camera, map, fixes");
  locate->add_option("--draw", loc.draw, "write a match picture per frame into this folder");
  locate->add_option("--dem", loc.dem,
                     "the ground's elevation model (any GDAL raster; its vertical datum stated, or set with --set "
                     "map.dem_datum=...): fixes are solved over it and their alt_m is WGS84 ellipsoidal");
  locate->add_option("--set", loc.sets, "override a parameter: node.param=value (repeatable)");
  locate->add_flag("--stats", loc.stats, "per-node statistics at the end");

  // The map builder and the bench run node types (feature stages): they load the plugins.
  std::unique_ptr<Session> session_ptr;
  auto load_plugins = [&] { session_ptr->load_plugins({}); };
  auto run_map_command = add_map_commands(app, load_plugins);
  auto run_eval_command = add_eval_command(app);
  auto run_report_command = add_report_command(app);
  auto run_swarm_command = add_swarm_command(app, [&] { session_ptr->load_plugins({}); });
  auto run_georef_command = add_georef_commands(app);
  auto run_ground_command = add_ground_commands(app);
  auto run_bench_command =
      add_bench_command(app, [&](const std::vector<std::filesystem::path>& paths) { session_ptr->load_plugins(paths); });

  for (auto* sub : {run, validate, plugins, describe, graph, simulate, locate}) sub->fallthrough();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kOk : kInvalid;
  }
  if (!set_log_level(log_level)) {
    std::cerr << "skyfix: unknown --log-level '" << log_level << "' (trace, debug, info, warn, error, off)\n";
    return kInvalid;
  }

  session_ptr = std::make_unique<Session>(setup);
  Session& session = *session_ptr;
  if (embedded && configs.empty()) configs.push_back(Session::kEmbedded);
  if (embedded && config.empty()) config = Session::kEmbedded;
  if (*run) return cmd_run(session, configs, sets, stats, trace, pins, live);
  if (*validate) return cmd_validate(session, config, sets, pins);
  if (*plugins) return cmd_plugins(session);
  if (*describe) return cmd_describe(session, type, all, markdown, messages);
  if (*graph) return cmd_graph(session, config, sets, out);
  if (*simulate) return cmd_simulate(config, sets, quiet);
  if (*locate) return cmd_locate(session, loc);
  if (const int rc = run_map_command(); rc >= 0) return rc;
  if (const int rc = run_eval_command(); rc >= 0) return rc;
  if (const int rc = run_report_command(); rc >= 0) return rc;
  if (const int rc = run_swarm_command(); rc >= 0) return rc;
  if (const int rc = run_georef_command(); rc >= 0) return rc;
  if (const int rc = run_ground_command(); rc >= 0) return rc;
  if (const int rc = run_bench_command(); rc >= 0) return rc;
  return kInvalid;
}

}  // namespace skyfix::cli
