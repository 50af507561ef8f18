// The ground stereo tracker per synchronized pixel pair, on one core: the SVR mapper (trained on
// the simulated cage, the paper's parameters) and triangulation with and without the Ceres
// refinement. The seed asks for 30 Hz with two cameras.
//
//   build/bin/ground_bench                     # figures in docs/results.md
#include <benchmark/benchmark.h>

#include "skyfix/estimators/ground/svr_mapper.h"
#include "skyfix/estimators/ground/triangulation.h"
#include "skyfix/sensors/sim/cage.h"

namespace {

using namespace skyfix;

struct Cage {
  sim::CageSim sim;
  std::vector<Eigen::VectorXd> pixels;
  std::vector<Eigen::Vector3d> truth;
  std::vector<std::vector<TriangulationView>> views;
  SvrMapper svr;
  Cage() {
    sim::CageOptions o;
    o.duration_s = 60;
    o.clock_offset_s = {0, 0};  // simultaneous frames: pairs without interpolation
    o.jitter_s = 0;
    sim = sim::simulate_cage(o);
    std::vector<const sim::CageFrame*> c0, c1;
    for (const auto& f : sim.frames) (f.camera == 0 ? c0 : c1).push_back(&f);
    for (std::size_t k = 0; k < std::min(c0.size(), c1.size()); ++k) {
      if (!std::isfinite(c0[k]->pixel.x()) || !std::isfinite(c1[k]->pixel.x())) continue;
      Eigen::VectorXd x(4);
      x << c0[k]->pixel, c1[k]->pixel;
      pixels.push_back(x);
      truth.push_back(sim.position(c0[k]->true_t_s));
      std::vector<TriangulationView> v(2);
      for (int c = 0; c < 2; ++c) {
        v[c].camera = sim.cameras[c].model;
        v[c].centre = sim.cameras[c].centre;
        v[c].pixel = (c == 0 ? c0 : c1)[k]->pixel;
      }
      views.push_back(v);
    }
    svr = SvrMapper::train(pixels, truth);
  }
};

const Cage& cage() {
  static const Cage c;
  return c;
}

void BM_SvrPredict(benchmark::State& state) {
  const Cage& c = cage();
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(c.svr.predict(c.pixels[k]));
    k = (k + 1) % c.pixels.size();
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_Triangulate(benchmark::State& state) {
  const Cage& c = cage();
  TriangulationOptions o;
  o.refine = state.range(0) != 0;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(triangulate(c.views[k], o));
    k = (k + 1) % c.views.size();
  }
  state.SetItemsProcessed(state.iterations());
}

}  // namespace

BENCHMARK(BM_SvrPredict)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Triangulate)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
