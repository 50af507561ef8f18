#include "skyfix/estimators/ground/cage_dataset.h"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"

namespace skyfix {
namespace fs = std::filesystem;
namespace {

std::ofstream open_for_writing(const fs::path& f) {
  fs::create_directories(f.parent_path());
  std::ofstream out(f);
  if (!out) throw Error("cannot write '" + f.string() + "'");
  out.precision(10);
  return out;
}

void write_calibration(const fs::path& f, const CameraModel& m, double fps) {
  auto out = open_for_writing(f);
  const auto d = m.distortion();
  out << "{\n  \"K-matrix\": [[" << m.fx() << ", 0.0, " << m.cx() << "], [0.0, " << m.fy() << ", " << m.cy()
      << "], [0.0, 0.0, 1.0]],\n  \"distCoeff\": [";
  for (std::size_t k = 0; k < d.size(); ++k) out << (k ? ", " : "") << d[k];
  out << "],\n";
  if (m.model() == "fisheye") out << "  \"distortion_model\": \"fisheye\",\n";
  out << "  \"fps\": " << fps << ",\n  \"resolution\": [" << m.width() << ", " << m.height() << "]\n}\n";
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

}  // namespace

CageDatasetSummary write_cage_dataset(const sim::CageSim& sim, const std::vector<std::string>& names,
                                      const fs::path& dir, const CageDatasetOptions& o) {
  const auto n = sim.cameras.size();
  if (names.size() != n)
    throw Error("write_cage_dataset: " + std::to_string(names.size()) + " names for " + std::to_string(n) + " cameras");
  const auto& so = sim.options;
  auto rate = [&](std::size_t c) {
    return c < so.rates_hz.size() && so.rates_hz[c] > 0 ? so.rates_hz[c] : so.camera_hz;
  };
  auto offset = [&](std::size_t c) { return c < so.clock_offset_s.size() ? so.clock_offset_s[c] : 0.0; };
  CageDatasetSummary summary;
  auto list = open_for_writing(dir / "cameras.txt");
  for (std::size_t c = 0; c < n; ++c) {
    const std::string device = "sim_" + names[c];
    list << names[c] << " - " << device << "\n";
    write_calibration(dir / "calibration" / device / (device + ".json"), *sim.cameras[c].model, rate(c));
  }
  // Each camera's frames in its own order (sim.frames is in true-time order, all cameras).
  std::vector<std::vector<const sim::CageFrame*>> frames(n);
  for (const auto& f : sim.frames) frames[static_cast<std::size_t>(f.camera)].push_back(&f);
  for (std::size_t c = 0; c < n; ++c) {
    std::sort(frames[c].begin(), frames[c].end(), [](const auto* a, const auto* b) { return a->t_s < b->t_s; });
    const auto& cam = sim.cameras[c];
    CageDatasetCamera s;
    s.name = names[c];
    s.fps = rate(c);
    std::unique_ptr<sim::CageRenderer> renderer;
    BlobDetector detector(o.detector);
    if (o.render) renderer = std::make_unique<sim::CageRenderer>(sim, static_cast<int>(c), o.scene);
    auto out = open_for_writing(dir / "detections" / (names[c] + ".txt"));
    out << " frame no.            x            y\n";
    std::vector<double> errors;
    for (std::size_t k = 0; k < frames[c].size(); ++k) {
      const sim::CageFrame& f = *frames[c][k];
      // Where the drone's centre truly is in this frame (NaN: behind, outside, occluded).
      Eigen::Vector2d truth = Eigen::Vector2d::Constant(NAN);
      if (!f.occluded && (renderer || (f.true_t_s >= 0 && f.true_t_s <= so.duration_s))) {  // as labelled
        const auto p = cam.model->project(cam.q_world_camera.conjugate() * (sim.position(f.true_t_s) - cam.centre));
        if (p && cam.model->contains(*p)) truth = *p;
      }
      Eigen::Vector2d label = Eigen::Vector2d::Constant(NAN);
      if (renderer) {
        if (const auto b = detector.detect(renderer->render(f))) label = {b->centre.x, b->centre.y};
      } else {
        label = f.pixel;
      }
      ++s.frames;
      s.in_view += std::isfinite(truth.x());
      if (std::isfinite(label.x())) {
        ++s.labelled;
        if (std::isfinite(truth.x())) errors.push_back((label - truth).norm());
        if (!std::isfinite(truth.x()) || (label - truth).norm() > 10) ++s.wrong_labels;
        out << k + 1 << " " << format_fixed(label.x(), 3) << " " << format_fixed(label.y(), 3) << "\n";
      } else {
        out << k + 1 << " 0 0\n";
      }
    }
    if (!out) throw Error("error writing '" + (dir / "detections" / (names[c] + ".txt")).string() + "'");
    s.label_error_median_px = percentile(errors, 0.5);
    s.label_error_p99_px = percentile(errors, 0.99);
    if (o.progress)
      o.progress(names[c] + ": " + std::to_string(s.frames) + " frames at " + format_fixed(s.fps, 2) + " fps, " +
                 std::to_string(s.labelled) + " labelled (" + std::to_string(s.in_view) + " in view), label error median " +
                 format_fixed(s.label_error_median_px, 2) + " px, " + std::to_string(s.wrong_labels) + " wrong");
    summary.cameras.push_back(s);
  }
  // The truth: the track with time stamps, the sync of every pair, the cameras.
  auto rtk = open_for_writing(dir / "trajectory" / "rtk.txt");
  rtk << "# t E N U: the simulated truth (s, m)\n";
  // Over every exposure's time: rendered frames show the path before 0 s and after the end too.
  double t0 = 0, t1 = so.duration_s;
  for (const auto& f : sim.frames) t0 = std::min(t0, f.true_t_s), t1 = std::max(t1, f.true_t_s);
  for (double t = std::floor(t0 * o.track_hz) / o.track_hz; t <= t1 + 1 / o.track_hz; t += 1 / o.track_hz) {
    const Eigen::Vector3d p = sim.position(t);
    rtk << format_fixed(t, 4) << " " << format_fixed(p.x(), 5) << " " << format_fixed(p.y(), 5) << " "
        << format_fixed(p.z(), 5) << "\n";
  }
  // Frame i of camera r is exposed at (i - 1) / rate_r - offset_r (true time), which is frame
  // 1 + rate_c (t + offset_c) of camera c.
  auto alpha_csv = open_for_writing(dir / "sync_alpha.csv");
  auto beta_csv = open_for_writing(dir / "sync_beta.csv");
  for (auto* f : {&alpha_csv, &beta_csv}) {
    *f << "ref_cam";
    for (std::size_t c = 0; c < n; ++c) *f << "," << names[c];
    *f << "\n";
  }
  for (std::size_t r = 0; r < n; ++r) {
    alpha_csv << names[r];
    beta_csv << names[r];
    for (std::size_t c = 0; c < n; ++c) {
      const double alpha = rate(c) / rate(r);
      alpha_csv << "," << alpha;
      beta_csv << "," << 1 - alpha + rate(c) * (offset(c) - offset(r));
    }
    alpha_csv << "\n";
    beta_csv << "\n";
  }
  if (o.survey) {
    auto campos = open_for_writing(dir / "camera-locations" / "campos.txt");
    for (const auto& cam : sim.cameras) campos << cam.centre.x() << " " << cam.centre.y() << " " << cam.centre.z() << "\n";
  }
  auto truth = open_for_writing(dir / "truth" / "cameras.csv");
  truth << "name,x_m,y_m,z_m,qw,qx,qy,qz,fps,clock_offset_s\n";
  for (std::size_t c = 0; c < n; ++c) {
    const auto& cam = sim.cameras[c];
    const auto& q = cam.q_world_camera;
    truth << names[c] << "," << cam.centre.x() << "," << cam.centre.y() << "," << cam.centre.z() << "," << q.w() << ","
          << q.x() << "," << q.y() << "," << q.z() << "," << rate(c) << "," << offset(c) << "\n";
  }
  return summary;
}

}  // namespace skyfix
