// Engine overhead: packets through a chain of passthrough nodes, for both executors.
//
//   build/bin/engine_bench --benchmark_counters_tabular=true
//
// A chain of N passthroughs has N+1 deliveries per packet (source -> p1 -> ... -> pN -> sink).
// The per-hop overhead is the time per packet, less that of the N = 0 chain (source -> sink),
// divided by N; docs/results.md reports it for N = 10.
#include <benchmark/benchmark.h>

#include <string>

#include "skyfix/core/config/config.h"
#include "skyfix/core/graph/executor.h"
#include "skyfix/core/plugin/plugin_loader.h"

namespace {

constexpr int kPackets = 200000;

void load_plugins() {
  static bool done = [] {
    skyfix::Diagnostics d;
    skyfix::PluginLoader().load_all({}, d);
    return true;
  }();
  (void)done;
}

std::unique_ptr<skyfix::Graph> chain(int hops, const std::string& executor) {
  std::string t = "[executor]\n" + executor + "\n[[node]]\nname = \"n0\"\ntype = \"signal_source\"\nrate_hz = 1000000\n" +
                  "duration_s = " + std::to_string(kPackets / 1e6) + "\nwaveform = \"constant\"\n";
  for (int i = 1; i <= hops; ++i)
    t += "[[node]]\nname = \"n" + std::to_string(i) + "\"\ntype = \"passthrough\"\ninputs = { in = \"n" +
         std::to_string(i - 1) + "\" }\n";
  t += "[[node]]\nname = \"sink\"\ntype = \"null_sink\"\ninputs = { in = \"n" + std::to_string(hops) + "\" }\n";
  skyfix::Diagnostics d;
  auto spec = skyfix::parse_config(t, "<bench>", ".", d);
  auto g = skyfix::Graph::build(spec, skyfix::NodeRegistry::global(), d);
  if (!g) throw std::runtime_error(d.str());
  return g;
}

void run_chain(benchmark::State& state, const std::string& executor) {
  load_plugins();
  const int hops = static_cast<int>(state.range(0));
  auto g = chain(hops, executor);
  for (auto _ : state) {
    auto stats = skyfix::run_graph(*g);
    if (stats.nodes.back().packets_in != kPackets) state.SkipWithError("packets lost");
  }
  state.SetItemsProcessed(state.iterations() * kPackets);
  state.counters["ns_per_packet"] =
      benchmark::Counter(double(kPackets), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["deliveries"] = hops + 1;
}

void BM_ChainReplay(benchmark::State& state) { run_chain(state, "type = \"replay\""); }
void BM_ChainRealtime(benchmark::State& state) {
  run_chain(state, "type = \"realtime\"\nspeed = 0\ndrop_policy = \"block\"\nthreads = 2\nqueue_size = 256");
}

BENCHMARK(BM_ChainReplay)->Arg(0)->Arg(10)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ChainRealtime)->Arg(0)->Arg(10)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
