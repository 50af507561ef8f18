// A simulated flight over ground cameras, as their 2D labels: four cameras around a 120 m
// field with different frame rates and start times, label noise and gaps (tests of the
// multi-camera reconstruction, estimators/ground/multiview.h).
#pragma once

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "skyfix/estimators/ground/multiview.h"
#include "skyfix/sensors/camera/camera_model.h"

namespace skyfix::testing {

// A flight of `duration_s` over a 120 m field: loops and climbs between 15 and 45 m.
inline Eigen::Vector3d flight(double t) {
  return {40 * std::sin(0.11 * t) + 10 * std::sin(0.37 * t), 35 * std::sin(0.07 * t + 1) + 8 * std::cos(0.29 * t),
          30 + 12 * std::sin(0.05 * t) + 3 * std::sin(0.41 * t)};
}

struct SimCamera {
  std::string id;
  Eigen::Vector3d centre;
  double fps, start_s;  // the time of its frame 1
  std::shared_ptr<const CameraModel> model;
  Eigen::Quaterniond q_world_camera;
};

// Ground cameras around the field, tilted up towards its middle.
inline std::vector<SimCamera> cameras() {
  std::vector<SimCamera> c = {
      {"a", {-55, -10, 0.5}, 59.94, 0.0, nullptr, {}},
      {"b", {50, -30, 1.2}, 30.0, 7.3, nullptr, {}},
      {"c", {10, 55, -0.8}, 25.0, -4.1, nullptr, {}},
      {"d", {-20, -60, 0.0}, 29.97, 12.7, nullptr, {}},
  };
  for (auto& k : c) {
    k.model = PinholeCamera::make(1920, 1080, 1000, 1000, 960, 540, {-0.1, 0.02, 0, 0, 0});
    const Eigen::Vector3d look = (Eigen::Vector3d(0, 0, 30) - k.centre).normalized();
    const Eigen::Vector3d right = look.cross(Eigen::Vector3d::UnitZ()).normalized();
    Eigen::Matrix3d R;  // columns: camera x (right), y (down), z (forward) in the world
    R.col(2) = look;
    R.col(0) = right;
    R.col(1) = look.cross(right);
    k.q_world_camera = Eigen::Quaterniond(R);
  }
  return c;
}

inline std::vector<MultiviewView> render(const std::vector<SimCamera>& cams, double duration_s, double noise_px,
                                         unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, noise_px);
  std::vector<MultiviewView> views;
  for (const auto& c : cams) {
    MultiviewView v{c.id, c.model, c.fps, 1, {}};
    const int frames = static_cast<int>((duration_s - c.start_s) * c.fps);
    for (int f = 1; f <= frames; ++f) {
      const double t = c.start_s + (f - 1) / c.fps;
      Eigen::Vector2d px = Eigen::Vector2d::Constant(NAN);
      const bool gap = std::fmod(t + 3 * c.fps, 40.0) < 2.0;  // a 2 s gap every 40 s, different per camera
      if (t >= 0 && !gap) {
        const auto p = c.model->project(c.q_world_camera.conjugate() * (flight(t) - c.centre));
        if (p && c.model->contains(*p)) px = *p + Eigen::Vector2d(n(rng), n(rng));
      }
      v.pixels.push_back(px);
    }
    views.push_back(std::move(v));
  }
  return views;
}

// Frame i of camera a is frame alpha i + beta of camera b.
inline void true_sync(const SimCamera& a, const SimCamera& b, double* alpha, double* beta) {
  *alpha = b.fps / a.fps;
  *beta = 1 + (a.start_s - b.start_s) * b.fps - *alpha;
}

}  // namespace skyfix::testing
