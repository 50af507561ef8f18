#include "skyfix/sensors/sim/cage_render.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace skyfix::sim {
namespace {

// Value noise on a periodic 64 x 64 lattice, bilinear, summed over four octaves: in [0, 1).
class CloudNoise {
 public:
  explicit CloudNoise(unsigned seed) : lattice_(64 * 64) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0, 1);
    for (auto& v : lattice_) v = u(rng);
  }
  double at(double x, double y) const {
    double sum = 0, amp = 0.5, norm = 0;
    for (int k = 0; k < 4; ++k, x *= 2.03, y *= 2.03, amp *= 0.5) {
      sum += amp * value(x + 17.1 * k, y - 9.3 * k);
      norm += amp;
    }
    return sum / norm;
  }

 private:
  double value(double x, double y) const {
    const double fx = std::floor(x), fy = std::floor(y);
    const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
    const double tx = x - fx, ty = y - fy;
    const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
    auto l = [&](int i, int j) { return double(lattice_[((j & 63) << 6) | (i & 63)]); };
    const double a = l(ix, iy) + sx * (l(ix + 1, iy) - l(ix, iy));
    const double b = l(ix, iy + 1) + sx * (l(ix + 1, iy + 1) - l(ix, iy + 1));
    return a + sy * (b - a);
  }
  std::vector<float> lattice_;
};

double smoothstep(double a, double b, double x) {
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

}  // namespace

CageRenderer::CageRenderer(const CageSim& sim, int camera, const CageSceneOptions& o)
    : sim_(sim), camera_(camera), o_(o) {
  const CageCamera& cam = sim.cameras.at(static_cast<std::size_t>(camera));
  const int w = cam.model->width(), h = cam.model->height();
  background_.create(h, w, CV_32F);
  rays_.create(h, w, CV_32FC3);
  const CloudNoise noise(o.seed);
  const double sin_horizon = std::sin(o.horizon_deg * M_PI / 180);
  const Eigen::Matrix3d R = cam.q_world_camera.toRotationMatrix();
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const Eigen::Vector2d px(u, v);
      const Eigen::Vector3d rc = cam.model->unproject(px);
      const auto back = cam.model->project(rc);
      if (!back || (*back - px).norm() > 0.5) {  // outside the lens's field
        background_.at<float>(v, u) = 0;
        rays_.at<cv::Vec3f>(v, u) = cv::Vec3f(0, 0, 0);
        continue;
      }
      const Eigen::Vector3d d = R * rc;
      rays_.at<cv::Vec3f>(v, u) = cv::Vec3f(float(d.x()), float(d.y()), float(d.z()));
      double g;
      if (d.z() < sin_horizon) {
        g = o.ground_level;
      } else {
        g = o.sky_horizon + (o.sky_zenith - o.sky_horizon) * std::sqrt(d.z());
        const Eigen::Vector2d q = d.head<2>() * (o.cloud_height_m / d.z()) / o.cloud_scale_m;
        const double c = smoothstep(1 - o.cloud_cover - 0.08, 1 - o.cloud_cover + 0.08, noise.at(q.x(), q.y()));
        g += c * (o.cloud_level - g);
        // The structure overhead: a beam grid on the plane z = structure_height_m.
        const double up = o.structure_height_m - cam.centre.z();
        if (up > 0) {
          const Eigen::Vector3d p = cam.centre + d * (up / d.z());
          if (std::abs(p.x()) <= o.structure_half_m && std::abs(p.y()) <= o.structure_half_m) {
            auto on_beam = [&](double x) {
              const double r = x / o.beam_spacing_m - std::round(x / o.beam_spacing_m);
              return std::abs(r) * o.beam_spacing_m < o.beam_width_m / 2;
            };
            if (on_beam(p.x() + o.structure_half_m) || on_beam(p.y() + o.structure_half_m)) g = o.structure_level;
          }
        }
      }
      background_.at<float>(v, u) = static_cast<float>(g);
    }
}

cv::Mat CageRenderer::render(const CageFrame& f) const {
  const CageCamera& cam = sim_.cameras.at(static_cast<std::size_t>(camera_));
  const double gain = 1 + o_.light_drift * std::sin(2 * M_PI * f.true_t_s / o_.light_period_s);
  cv::Mat img = background_ * gain;
  const Eigen::Vector3d p = sim_.position(f.true_t_s);
  const Eigen::Vector3d pc = cam.q_world_camera.conjugate() * (p - cam.centre);
  const auto centre = cam.model->project(pc);
  const double dist = pc.norm();
  if (!f.occluded && centre && dist > o_.drone_radius_m) {
    // The sphere covers an angle asin(r / D) around its centre; the box holds it with room for
    // the lens's distortion.
    const double f_px = std::max(cam.model->fx(), cam.model->fy());
    const double half = 1.6 * std::asin(o_.drone_radius_m / dist) * f_px + 3;
    const int u0 = std::max(0, int(centre->x() - half)), u1 = std::min(img.cols - 1, int(centre->x() + half));
    const int v0 = std::max(0, int(centre->y() - half)), v1 = std::min(img.rows - 1, int(centre->y() + half));
    const Eigen::Vector3d to = p - cam.centre;
    const double footprint = dist / f_px;  // metres per pixel at the drone
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u) {
        const cv::Vec3f r = rays_.at<cv::Vec3f>(v, u);
        const Eigen::Vector3d d(r[0], r[1], r[2]);
        const double along = to.dot(d);
        if (along <= 0) continue;
        const double miss = (to - along * d).norm();
        const double cover = std::clamp((o_.drone_radius_m - miss) / footprint + 0.5, 0.0, 1.0);
        float& g = img.at<float>(v, u);
        g = static_cast<float>(g + cover * (o_.drone_level - g));
      }
  }
  cv::Mat noise(img.size(), CV_32F);
  cv::RNG rng(o_.seed * 7919u + static_cast<unsigned>(camera_) * 104729u + static_cast<unsigned>(f.t_s * 1e3));
  rng.fill(noise, cv::RNG::NORMAL, 0, o_.noise_level);
  noise.setTo(0, background_ == 0);  // outside the lens's field stays black
  img += noise;
  cv::Mat out;
  img.convertTo(out, CV_8U);
  return out;
}

}  // namespace skyfix::sim
