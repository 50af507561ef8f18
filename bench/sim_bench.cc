// Simulator rendering speed: frames of 640x480 from the default 4096 x 4096 world, one core.
//
//   build/bin/sim_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/sim/renderer.h"
#include "skyfix/sensors/sim/trajectory.h"
#include "skyfix/sensors/sim/world.h"

namespace {

using namespace skyfix;

std::shared_ptr<const GeoRaster> world() {
  static auto w = std::make_shared<const GeoRaster>(sim::generate_world(sim::WorldOptions{}));
  return w;
}

sim::CameraPose pose(int i) {
  sim::CameraPose p;
  p.position = Eigen::Vector3d(-300 + i % 600, -200 + (i * 7) % 400, 100);
  p.q_world_camera = Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * i, Eigen::Vector3d::UnitZ()) *
                                        Eigen::AngleAxisd(M_PI + 0.05, Eigen::Vector3d::UnitX()));
  return p;
}

void render(benchmark::State& state, std::shared_ptr<const CameraModel> cam, bool photometry) {
  sim::Renderer r(world(), cam);
  sim::Rng rng(1);
  sim::Photometry ph;
  if (photometry) {
    ph.gain = 1.05;
    ph.offset = 2;
    ph.noise_sigma = 2;
    ph.blur_px = {3, 1};
  }
  int i = 0;
  for (auto _ : state) {
    cv::Mat img = photometry ? r.render(pose(i++), ph, rng) : r.render(pose(i++));
    benchmark::DoNotOptimize(img.data);
  }
  state.counters["fps"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_RenderPinhole(benchmark::State& s) { render(s, PinholeCamera::make(640, 480, 500, 500, 319.5, 239.5), false); }
void BM_RenderPinholeWithPhotometry(benchmark::State& s) {
  render(s, PinholeCamera::make(640, 480, 500, 500, 319.5, 239.5), true);
}
void BM_RenderFisheye(benchmark::State& s) {
  render(s, FisheyeCamera::make(640, 480, 250, 250, 319.5, 239.5, {0.05, -0.01, 0.002, -0.0005}), false);
}
void BM_RenderFisheyeWithPhotometry(benchmark::State& s) {
  render(s, FisheyeCamera::make(640, 480, 250, 250, 319.5, 239.5, {0.05, -0.01, 0.002, -0.0005}), true);
}
void BM_TrajectoryState(benchmark::State& s) {
  sim::FlightPlanOptions o;
  auto t = sim::make_flight(o);
  double x = 0;
  for (auto _ : s) benchmark::DoNotOptimize(t->state(x += 0.01));
}

BENCHMARK(BM_RenderPinhole)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderPinholeWithPhotometry)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderFisheye)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderFisheyeWithPhotometry)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_TrajectoryState)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
