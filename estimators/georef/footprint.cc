#include "skyfix/estimators/georef/footprint.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "skyfix/core/geo/frames.h"
#include "skyfix/core/msg/message.h"

namespace skyfix {

GroundHeight flat_ground(double z) {
  return [z](double, double) -> std::optional<double> { return z; };
}

std::optional<Eigen::Vector3d> ground_point(const CameraModel& camera, const CameraPose& pose,
                                            const GroundHeight& ground, const Eigen::Vector2d& pixel,
                                            std::string* problem) {
  const Eigen::Vector3d d = pose.q_world_camera * camera.unproject(pixel);
  const Eigen::Vector3d& o = pose.p_world;
  auto fail = [&](std::string why) -> std::optional<Eigen::Vector3d> {
    if (problem) *problem = std::move(why);
    return std::nullopt;
  };
  if (d.z() > -1e-3)
    return fail("the ray through pixel (" + format_number(pixel.x()) + ", " + format_number(pixel.y()) +
                ") points at or above the horizon");
  std::optional<double> h = ground(o.x(), o.y());
  if (!h) return fail("the ground height under the camera is unknown (outside the DEM)");
  Eigen::Vector3d x = o;
  for (int it = 0; it < 50; ++it) {
    const double t = (*h - o.z()) / d.z();
    if (t <= 0)
      return fail("the camera is below the ground (" + format_number(o.z()) + " m, ground " + format_number(*h) +
                  " m)");
    x = o + t * d;
    const std::optional<double> h2 = ground(x.x(), x.y());
    if (!h2)
      return fail("the DEM does not cover the ground seen at pixel (" + format_number(pixel.x()) + ", " +
                  format_number(pixel.y()) + ")");
    if (std::fabs(*h2 - *h) < 0.01) {
      x = o + ((*h2 - o.z()) / d.z()) * d;
      return x;
    }
    h = 0.5 * (*h + *h2);  // damped: converges on slopes steeper than the ray
  }
  return fail("the ray through pixel (" + format_number(pixel.x()) + ", " + format_number(pixel.y()) +
              ") does not settle on the DEM (a cliff or an overhang)");
}

Footprint ground_footprint(const CameraModel& camera, const CameraPose& pose, const GroundHeight& ground,
                           int per_edge) {
  Footprint f;
  const double w = camera.width() - 1, hgt = camera.height() - 1;
  std::vector<Eigen::Vector2d> border;
  const int n = std::max(2, per_edge);
  for (int i = 0; i < n - 1; ++i) border.emplace_back(-0.5 + (w + 1) * i / (n - 1), -0.5);       // top, left to right
  for (int i = 0; i < n - 1; ++i) border.emplace_back(w + 0.5, -0.5 + (hgt + 1) * i / (n - 1));  // right, down
  for (int i = 0; i < n - 1; ++i)
    border.emplace_back(w + 0.5 - (w + 1) * i / (n - 1), hgt + 0.5);  // bottom, right to left
  for (int i = 0; i < n - 1; ++i) border.emplace_back(-0.5, hgt + 0.5 - (hgt + 1) * i / (n - 1));  // left, up
  for (const auto& px : border) {
    std::string why;
    const auto g = ground_point(camera, pose, ground, px, &why);
    if (!g) {
      f.problem = why;
      f.ring.clear();
      return f;
    }
    f.ring.push_back(*g);
  }
  std::string why;
  const auto c = ground_point(camera, pose, ground, {camera.cx(), camera.cy()}, &why);
  if (!c) {
    f.problem = why;
    return f;
  }
  f.centre = *c;
  f.area_m2 = polygon_area(f.ring);
  f.valid = true;
  return f;
}

double signed_polygon_area(const std::vector<Eigen::Vector3d>& ring) {
  double a = 0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const auto& p = ring[i];
    const auto& q = ring[(i + 1) % ring.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return a / 2;
}

double polygon_area(const std::vector<Eigen::Vector3d>& ring) { return std::fabs(signed_polygon_area(ring)); }

double overlap_fraction(const Footprint& a, const Footprint& b) {
  if (!a.valid || !b.valid || a.area_m2 <= 0) return 0;
  const Eigen::Vector3d origin = a.centre;  // float precision: work near the footprints
  auto pts = [&](const Footprint& f) {
    std::vector<cv::Point2f> v;
    for (const auto& p : f.ring)
      v.emplace_back(static_cast<float>(p.x() - origin.x()), static_cast<float>(p.y() - origin.y()));
    std::vector<cv::Point2f> hull;
    cv::convexHull(v, hull);
    return hull;
  };
  std::vector<cv::Point2f> inter;
  const float area = cv::intersectConvexConvex(pts(a), pts(b), inter, true);
  return area > 0 ? area / a.area_m2 : 0;
}

Eigen::Quaterniond camera_attitude_from_gimbal(double yaw_deg, double pitch_deg, double roll_deg) {
  return (geo::attitude_from_ypr_deg(yaw_deg, pitch_deg, roll_deg) * gimbal_camera_mount()).normalized();
}

Eigen::Quaterniond camera_attitude_from_body(const Eigen::Quaterniond& q_world_body,
                                             const Eigen::Quaterniond& q_body_camera) {
  return (q_world_body * q_body_camera).normalized();
}

}  // namespace skyfix
