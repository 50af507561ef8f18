#include "skyfix/sensors/sim/cage.h"

#include <cmath>
#include <algorithm>
#include <random>

namespace skyfix::sim {

Eigen::Vector3d CageSim::position(double t) const {
  // Each axis: a sum of three slow sines scaled into [-1, 1], then into the cage.
  Eigen::Vector3d u = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < amp_.size(); ++k)
    u += amp_[k].cwiseProduct((freq_[k] * t + phase_[k]).array().sin().matrix());
  return centre_ + half_.cwiseProduct(u);
}

CageSim simulate_cage(const CageOptions& o, const std::vector<CageCamera>& cameras) {
  CageSim s;
  s.options = o;
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> uf(0.05, 0.25), up(0, 2 * M_PI);
  // Amplitudes 0.5, 0.3, 0.2 sum to 1: the path stays inside the box.
  for (double a : {0.5, 0.3, 0.2}) {
    s.amp_.push_back(Eigen::Vector3d::Constant(a));
    s.freq_.push_back({2 * M_PI * uf(rng), 2 * M_PI * uf(rng), 2 * M_PI * uf(rng)});
    s.phase_.push_back({up(rng), up(rng), up(rng)});
  }
  const Eigen::Vector3d lo(-o.size_m.x() / 2 + o.margin_m, -o.size_m.y() / 2 + o.margin_m, o.margin_m + 0.3);
  const Eigen::Vector3d hi(o.size_m.x() / 2 - o.margin_m, o.size_m.y() / 2 - o.margin_m, o.size_m.z() - o.margin_m);
  s.centre_ = 0.5 * (lo + hi);
  s.half_ = 0.5 * (hi - lo);

  if (!cameras.empty()) {
    s.cameras = cameras;
  } else {
    const auto model = make_camera("fisheye", o.width, o.height, o.focal_px, o.focal_px, 0.5 * (o.width - 1),
                                   0.5 * (o.height - 1), o.distortion);
    for (int c = 0; c < o.cameras; ++c) {
      const double x = o.cameras == 1 ? 0 : -o.baseline_m / 2 + o.baseline_m * c / (o.cameras - 1);
      s.cameras.push_back({model, {x, 0, 0}, Eigen::Quaterniond::Identity()});
    }
  }
  const int n_cameras = static_cast<int>(s.cameras.size());
  for (double t = 0; t <= o.duration_s + 1e-9; t += 1 / o.mocap_hz) {
    s.mocap_t.push_back(t);
    s.mocap_p.push_back(s.position(t));
  }
  std::normal_distribution<double> jitter(0, o.jitter_s), noise(0, o.noise_px);
  for (int c = 0; c < n_cameras; ++c) {
    const double offset = c < static_cast<int>(o.clock_offset_s.size()) ? o.clock_offset_s[c] : 0;
    const double hz = c < static_cast<int>(o.rates_hz.size()) && o.rates_hz[c] > 0 ? o.rates_hz[c] : o.camera_hz;
    const auto n = static_cast<long>(std::floor(o.duration_s * hz + 1e-9));
    for (long k = 0; k <= n; ++k) {
      const double tc = static_cast<double>(k) / hz;
      CageFrame f;
      f.camera = c;
      f.t_s = tc;
      f.true_t_s = tc - offset + jitter(rng);
      for (const auto& occ : o.occlusions)
        f.occluded = f.occluded || (occ.camera == c && f.true_t_s >= occ.start_s && f.true_t_s < occ.end_s);
      if (!f.occluded && f.true_t_s >= 0 && f.true_t_s <= o.duration_s) {
        const auto& cam = s.cameras[c];
        const auto px = cam.model->project(cam.q_world_camera.conjugate() * (s.position(f.true_t_s) - cam.centre));
        if (px && cam.model->contains(*px)) f.pixel = *px + Eigen::Vector2d(noise(rng), noise(rng));
      }
      s.frames.push_back(f);
    }
  }
  std::sort(s.frames.begin(), s.frames.end(), [](const auto& a, const auto& b) { return a.true_t_s < b.true_t_s; });
  return s;
}

}  // namespace skyfix::sim
