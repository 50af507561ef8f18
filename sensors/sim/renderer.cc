#include "skyfix/sensors/sim/renderer.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix::sim {

Renderer::Renderer(std::shared_ptr<const GeoRaster> map, std::shared_ptr<const CameraModel> camera,
                   std::shared_ptr<const Dem> terrain, double plane_alt_m)
    : map_(std::move(map)), camera_(std::move(camera)), plane_alt_m_(plane_alt_m) {
  // A terrain with no relief at the plane's height is the plane: the exact homography path.
  if (terrain && !(terrain->min_height() == plane_alt_m && terrain->max_height() == plane_alt_m))
    terrain_ = std::move(terrain);
  if (map_->is_geographic()) throw Error("the simulator needs a projected (metric) map; warp it to UTM first");
  const auto& gt = map_->geotransform();
  if (gt[2] != 0 || gt[4] != 0) throw Error("the simulator needs a north-up map (no rotation terms)");
  center_crs_ = map_->pixel_to_crs({(map_->width() - 1) / 2.0, (map_->height() - 1) / 2.0});
  const auto d = camera_->distortion();
  homography_ok_ = camera_->model() == "pinhole" && !terrain_;
  for (double k : d) homography_ok_ &= k == 0;
  if (!homography_ok_) {
    rays_.create(camera_->height(), camera_->width(), CV_64FC3);
    for (int v = 0; v < camera_->height(); ++v)
      for (int u = 0; u < camera_->width(); ++u) {
        const Eigen::Vector3d r = camera_->unproject({double(u), double(v)});
        rays_.at<cv::Vec3d>(v, u) = cv::Vec3d(r.x(), r.y(), r.z());
      }
  }
}

std::optional<double> Renderer::ground_z(const Eigen::Vector2d& en) const {
  if (!terrain_) return 0.0;
  const auto h = terrain_->height_crs(center_crs_ + en);
  if (!h) return std::nullopt;
  return *h - plane_alt_m_;
}

std::optional<Eigen::Vector3d> Renderer::hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
  if (d.z() >= -1e-9) return std::nullopt;  // at or above the horizon: sees no ground
  if (!terrain_) return o + d * (-o.z() / d.z());
  const Eigen::Vector3d off(center_crs_.x(), center_crs_.y(), plane_alt_m_);
  const auto g = terrain_->intersect(o + off, d);
  if (!g) return std::nullopt;
  return *g - off;
}

std::optional<Eigen::Vector3d> Renderer::ground_point(const CameraPose& pose, const Eigen::Vector2d& px) const {
  return hit(pose.position, pose.q_world_camera * camera_->unproject(px));
}

Eigen::Vector3d Renderer::map_pixel_to_world(const Eigen::Vector2d& px) const {
  const Eigen::Vector2d xy = map_->pixel_to_crs(px) - center_crs_;
  return {xy.x(), xy.y(), 0};
}

Eigen::Vector2d Renderer::world_to_map_pixel(const Eigen::Vector3d& w) const {
  return map_->crs_to_pixel(center_crs_ + w.head<2>());
}

std::optional<Eigen::Vector2d> Renderer::project(const CameraPose& pose, const Eigen::Vector3d& world) const {
  const Eigen::Vector3d pc = pose.q_world_camera.conjugate() * (world - pose.position);
  auto px = camera_->project(pc);
  if (!px || !camera_->contains(*px)) return std::nullopt;
  return px;
}

cv::Mat Renderer::render(const CameraPose& pose) const {
  const cv::Mat& src = map_->image();
  cv::Mat out;
  const Eigen::Matrix3d r_cw = pose.q_world_camera.conjugate().toRotationMatrix();
  if (homography_ok_) {
    // Map pixel (u, v, 1) -> world (x, y, 0, 1) -> camera -> image: H = K [r1 r2 t] A.
    const Eigen::Vector3d t = -r_cw * pose.position;
    Eigen::Matrix3d m;
    m.col(0) = r_cw.col(0);
    m.col(1) = r_cw.col(1);
    m.col(2) = t;
    const auto& gt = map_->geotransform();
    Eigen::Matrix3d a;  // map pixel centre -> world xy (ENU about the map centre)
    a << gt[1], 0, gt[0] + 0.5 * gt[1] - center_crs_.x(), 0, gt[5], gt[3] + 0.5 * gt[5] - center_crs_.y(), 0, 0, 1;
    Eigen::Matrix3d k;
    k << camera_->fx(), 0, camera_->cx(), 0, camera_->fy(), camera_->cy(), 0, 0, 1;
    const Eigen::Matrix3d h = k * m * a;  // map -> image
    cv::Matx33d hcv;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) hcv(i, j) = h(i, j);
    cv::warpPerspective(src, out, hcv, cv::Size(camera_->width(), camera_->height()), cv::INTER_LINEAR,
                        cv::BORDER_CONSTANT, cv::Scalar::all(0));
    return out;
  }
  const Eigen::Matrix3d r_wc = r_cw.transpose();
  cv::Mat mapx(camera_->height(), camera_->width(), CV_32F), mapy(camera_->height(), camera_->width(), CV_32F);
  const auto& gt = map_->geotransform();
  cv::parallel_for_(cv::Range(0, camera_->height()), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      const cv::Vec3d* rr = rays_.ptr<cv::Vec3d>(v);
      float* mx = mapx.ptr<float>(v);
      float* my = mapy.ptr<float>(v);
      for (int u = 0; u < camera_->width(); ++u) {
        const auto g = hit(pose.position, r_wc * Eigen::Vector3d(rr[u][0], rr[u][1], rr[u][2]));
        if (!g) {
          mx[u] = my[u] = -1e6f;
          continue;
        }
        const double x = g->x() + center_crs_.x(), y = g->y() + center_crs_.y();
        mx[u] = static_cast<float>((x - gt[0]) / gt[1] - 0.5);
        my[u] = static_cast<float>((y - gt[3]) / gt[5] - 0.5);
      }
    }
  });
  cv::remap(src, out, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

cv::Mat Renderer::render(const CameraPose& pose, const Photometry& ph, Rng& rng) const {
  cv::Mat img = render(pose);
  const double blur = ph.blur_px.norm();
  if (blur > 0.5) {
    // A line kernel along the image motion: the exposure integrates the scene over that path.
    const int len = static_cast<int>(std::ceil(blur)) | 1;
    cv::Mat k(len, len, CV_32F, cv::Scalar(0));
    const Eigen::Vector2d dir = ph.blur_px / blur;
    const double c = (len - 1) / 2.0;
    cv::line(k, cv::Point2d(c - dir.x() * blur / 2, c - dir.y() * blur / 2),
             cv::Point2d(c + dir.x() * blur / 2, c + dir.y() * blur / 2), cv::Scalar(1), 1, cv::LINE_AA);
    k /= cv::sum(k)[0];
    cv::filter2D(img, img, -1, k);
  }
  if (ph.gain != 1 || ph.offset != 0) img.convertTo(img, -1, ph.gain, ph.offset);
  if (ph.noise_sigma > 0) {
    cv::Mat noise(img.size(), CV_16SC(img.channels()));
    cv::RNG cvrng(rng.next());
    cvrng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(ph.noise_sigma));
    cv::Mat wide;
    img.convertTo(wide, CV_16SC(img.channels()));
    wide += noise;
    wide.convertTo(img, CV_8UC(img.channels()));
  }
  return img;
}

}  // namespace skyfix::sim
