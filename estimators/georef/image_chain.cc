#include "skyfix/estimators/georef/image_chain.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <optional>

#include "skyfix/estimators/georef/photo_pair.h"

namespace skyfix {

ImageChain chain_photos_to_track(const std::vector<ChainPhoto>& photos, const ImageChainOptions& o,
                                 const std::function<void(int, int)>& progress) {
  const int n = static_cast<int>(photos.size());
  ImageChain r;
  r.photos.resize(n);
  // 1. Each photo's pixels -> its run's first photo's pixels.
  std::vector<Eigen::Matrix3d> to_first(n, Eigen::Matrix3d::Identity());
  std::vector<Eigen::Vector2d> centre(n), principal(n);
  std::vector<int> run_of(n, 0);
  cv::Mat prev;
  for (int i = 0; i < n; ++i) {
    if (progress) progress(i, n);
    cv::Mat cur = photos[i].image();
    principal[i] = Eigen::Vector2d(std::isfinite(photos[i].cx) ? photos[i].cx : (cur.cols - 1) / 2.0,
                                   std::isfinite(photos[i].cy) ? photos[i].cy : (cur.rows - 1) / 2.0);
    centre[i] = principal[i];
    if (photos[i].q_world_camera) {  // the pixel straight below the camera
      const Eigen::Vector3d down = photos[i].q_world_camera->inverse() * Eigen::Vector3d(0, 0, -1);
      if (down.z() > 0.1) centre[i] = principal[i] + photos[i].focal_px * down.head<2>() / down.z();
    }
    if (i > 0) {
      const auto h = photo_homography(prev, cur, o.min_inliers);  // i's pixels -> (i - 1)'s
      if (h) {
        to_first[i] = to_first[i - 1] * h->b_to_a;
        run_of[i] = run_of[i - 1];
      } else {
        run_of[i] = run_of[i - 1] + 1;  // a new run starts here
      }
    }
    prev = std::move(cur);
  }
  if (progress) progress(n, n);
  r.runs = n > 0 ? run_of.back() + 1 : 0;

  // 2. Per photo: its window in its own pixels (y flipped, so that the map to east/north is a
  // rotation) -> ENU by one similarity.
  std::vector<int> run_begin(n), run_end(n);  // [begin, end) of each photo's run
  for (int i = 0; i < n; ++i) run_begin[i] = i > 0 && run_of[i - 1] == run_of[i] ? run_begin[i - 1] : i;
  for (int i = n - 1; i >= 0; --i) run_end[i] = i + 1 < n && run_of[i + 1] == run_of[i] ? run_end[i + 1] : i + 1;
  for (int i = 0; i < n; ++i) {
    ChainedPhoto& p = r.photos[i];
    const int b = run_begin[i], e = run_end[i];
    if (e - b < o.min_photos) {
      p.why = "its run of matched photos is " + std::to_string(e - b) + " long (fewer than " +
              std::to_string(o.min_photos) + ")";
      continue;
    }
    const Eigen::Matrix3d from_first = to_first[i].inverse();
    // Photo i's pixels -> the plane of the window's fit: y flipped (nadir), or through the
    // camera's attitude onto the ground at unit height below it (ENU metres per metre of height).
    const auto& q = photos[i].q_world_camera;
    auto rectify = [&](const Eigen::Vector2d& x) -> std::optional<Eigen::Vector2d> {
      if (!q) return Eigen::Vector2d(x.x(), -x.y());
      const Eigen::Vector3d ray = *q * Eigen::Vector3d((x.x() - principal[i].x()) / photos[i].focal_px,
                                                       (x.y() - principal[i].y()) / photos[i].focal_px, 1);
      if (ray.z() > -0.1) return std::nullopt;  // at or above the horizon
      return Eigen::Vector2d(ray.x() / -ray.z(), ray.y() / -ray.z());
    };
    auto fit = [&](int lo, int hi, Eigen::Matrix3d& A, double& extent, double& rms) {
      Eigen::MatrixXd src(2, hi - lo), dst(2, hi - lo);
      int count = 0;
      for (int j = lo; j < hi; ++j)
        if (const auto g = rectify((from_first * to_first[j] * centre[j].homogeneous()).hnormalized())) {
          src.col(count) = *g;
          dst.col(count++) = photos[j].en;
        }
      src.conservativeResize(2, count), dst.conservativeResize(2, count);
      extent = 0, rms = 0;
      if (count < 3) return;
      const Eigen::Vector2d mean = dst.rowwise().mean();
      for (int k = 0; k < count; ++k) extent = std::max(extent, (dst.col(k) - mean).norm() * 2);
      A = Eigen::umeyama(src, dst, true);
      double sum2 = 0;
      for (int k = 0; k < count; ++k) sum2 += ((A * src.col(k).homogeneous()).head<2>() - dst.col(k)).squaredNorm();
      rms = std::sqrt(sum2 / count);
    };
    int w = o.window;
    Eigen::Matrix3d A;
    double extent = 0, rms = 0;
    for (;; ++w) {
      const int lo = std::max(b, i - w), hi = std::min(e, i + w + 1);
      fit(lo, hi, A, extent, rms);
      p.fitted = hi - lo;
      if (extent >= o.min_extent_m || (lo == b && hi == e)) break;
    }
    p.extent_m = extent, p.residual_rms_m = rms;
    if (extent < o.min_extent_m) {
      p.why = "its run of matched photos spans " + std::to_string(static_cast<int>(extent)) + " m (less than " +
              std::to_string(static_cast<int>(o.min_extent_m)) + " m of GNSS baseline)";
      continue;
    }
    const Eigen::Matrix2d L = A.topLeftCorner<2, 2>();
    p.ok = true;
    if (q) {  // L: metres per metre of height, and the turn of the stated heading
      p.height_m = std::sqrt(std::abs(L.determinant()));
      const Eigen::Vector3d up3 = *q * Eigen::Vector3d(0, -1, 0);
      const Eigen::Vector2d up = L * up3.head<2>();
      p.heading_deg = std::fmod(std::atan2(up.x(), up.y()) * 180 / M_PI + 360, 360);
    } else {  // L: metres per (flipped) pixel at photo i
      p.height_m = photos[i].focal_px * std::sqrt(std::abs(L.determinant()));
      const Eigen::Vector2d up = L * Eigen::Vector2d(0, 1);  // image up, y flipped
      p.heading_deg = std::fmod(std::atan2(up.x(), up.y()) * 180 / M_PI + 360, 360);
    }
  }
  return r;
}

}  // namespace skyfix
