// Odometry speed on one core at 640x480, against the naive OpenCV approach on the same frames:
//
//   OPENCV_FOR_THREADS_NUM=1 taskset -c 0 build/bin/odometry_bench --benchmark_counters_tabular=true
//     --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// (the VM's timings vary by up to 50 % between runs: report the median of five)
//
// Frames: 200 frames at 10 Hz of a multirotor flight at 100 m and 10 m/s over the default
// simulated world (two legs with a rounded 90-degree turn; the attitude tilts in the turn),
// rendered before the clock starts, with the true attitude and height.
//   BM_Odometry      klt_tracker + homography odometry (de-rotation, RANSAC, metric displacement)
//   BM_NaiveOpenCV   what an OpenCV script does: goodFeaturesToTrack + calcOpticalFlowPyrLK on
//                    every frame pair, findHomography(RANSAC) on raw pixels, the image centre's
//                    motion x height / f, turned by the heading (no de-rotation, no FB check)
// Counters: fps, and err_mm = mean per-frame displacement error against the truth.
#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "skyfix/core/geo/geodesy.h"
#include "skyfix/estimators/odometry/homography_odometry.h"
#include "skyfix/estimators/odometry/klt_tracker.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/sim/renderer.h"
#include "skyfix/sensors/sim/trajectory.h"
#include "skyfix/sensors/sim/world.h"

namespace {

using namespace skyfix;

struct Frame {
  cv::Mat gray;
  FrameGeometry g;
  Eigen::Vector3d position;
};

std::shared_ptr<const CameraModel> camera() {
  static auto c = PinholeCamera::make(640, 480, 500, 500, 319.5, 239.5, {});
  return c;
}

const std::vector<Frame>& flight() {
  static const std::vector<Frame> frames = [] {
    const auto world = std::make_shared<const GeoRaster>(sim::generate_world(sim::WorldOptions{}));
    const sim::Renderer r(world, camera());
    const sim::SmoothPath path({{-300, -300, 100}, {-200, -200, 100}, {-100, -300, 100}}, 10, 1.5);
    std::vector<Frame> out;
    for (int i = 0; i < 200; ++i) {
      const sim::TrajectoryState s = path.state(1.0 + 0.1 * i);
      Frame f;
      f.g = {s.q_world_body * downward_camera_mount(), s.p.z()};
      f.position = s.p;
      cv::Mat img = r.render({f.g.q_world_camera, s.p});
      if (img.channels() == 3) cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
      f.gray = img;
      out.push_back(f);
    }
    return out;
  }();
  return frames;
}

double error_mm(const Eigen::Vector3d& d, const Frame& a, const Frame& b) {
  return 1000 * (d.head<2>() - (b.position - a.position).head<2>()).norm();
}

void BM_Odometry(benchmark::State& state) {
  cv::setNumThreads(1);
  const auto& frames = flight();
  const HomographyOdometryOptions o;
  double err = 0, n = 0;
  std::size_t i = 0;
  const KltOptions ko;  // the klt_tracker defaults
  KltTracker klt{ko};
  for (auto _ : state) {
    const std::size_t k = i++ % frames.size();
    if (k == 0) {
      state.PauseTiming();
      klt = KltTracker{ko};
      state.ResumeTiming();
    }
    const KltResult r = klt.track(frames[k].gray);
    if (k == 0) continue;
    const msg::Displacement d = homography_displacement(r.previous, r.current, *camera(), frames[k - 1].g, frames[k].g, o);
    if (d.valid) err += error_mm(d.delta_enu, frames[k - 1], frames[k]), ++n;
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["err_mm"] = n ? err / n : NAN;
}

void BM_NaiveOpenCV(benchmark::State& state) {
  cv::setNumThreads(1);
  const auto& frames = flight();
  double err = 0, n = 0;
  std::size_t i = 0;
  const double f = 500;
  for (auto _ : state) {
    const std::size_t k = 1 + i++ % (frames.size() - 1);
    const Frame &a = frames[k - 1], &b = frames[k];
    std::vector<cv::Point2f> p0, p1;
    std::vector<unsigned char> st;
    std::vector<float> e;
    cv::goodFeaturesToTrack(a.gray, p0, 300, 0.01, 12);
    cv::calcOpticalFlowPyrLK(a.gray, b.gray, p0, p1, st, e, cv::Size(17, 17), 4);
    std::vector<cv::Point2f> q0, q1;
    for (std::size_t j = 0; j < p0.size(); ++j)
      if (st[j]) q0.push_back(p0[j]), q1.push_back(p1[j]);
    if (q0.size() < 8) continue;
    const cv::Mat H = cv::findHomography(q0, q1, cv::RANSAC, 2.0);
    if (H.empty()) continue;
    const cv::Mat c = (cv::Mat_<double>(3, 1) << 319.5, 239.5, 1);
    const cv::Mat c1 = H * c;
    const double dx = c.at<double>(0) - c1.at<double>(0) / c1.at<double>(2);
    const double dy = c.at<double>(1) - c1.at<double>(1) / c1.at<double>(2);
    // Image right/up -> ENU by the heading of image up.
    const Eigen::Vector3d up = b.g.q_world_camera * Eigen::Vector3d(0, -1, 0);
    const double yaw = std::atan2(up.y(), up.x());
    const double s = b.g.height_m / f;
    const Eigen::Vector2d fwd(std::cos(yaw), std::sin(yaw)), right(std::sin(yaw), -std::cos(yaw));
    const Eigen::Vector2d d = s * (dx * right - dy * fwd);
    err += error_mm(Eigen::Vector3d(d.x(), d.y(), 0), a, b), ++n;
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["err_mm"] = n ? err / n : NAN;
}

BENCHMARK(BM_Odometry)->Unit(benchmark::kMillisecond)->MinTime(5);
BENCHMARK(BM_NaiveOpenCV)->Unit(benchmark::kMillisecond)->MinTime(5);

}  // namespace

BENCHMARK_MAIN();
