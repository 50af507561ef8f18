#include "skyfix/estimators/georef/yaw_check.h"

#include <cmath>

#include "skyfix/estimators/georef/photo_pair.h"

namespace skyfix {

CameraPose rotate_about_optical_axis(const CameraPose& pose, double deg) {
  CameraPose p = pose;
  p.q_world_camera = (pose.q_world_camera * Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d::UnitZ())).normalized();
  return p;
}

std::optional<YawFromImages> yaw_from_images(const cv::Mat& image_i, const cv::Mat& image_j, const CameraModel& cam,
                                             const CameraPose& pose_i, const Eigen::Vector3d& target, int min_inliers) {
  // Where the stated pose puts the target.
  const Eigen::Vector3d pc = pose_i.q_world_camera.inverse() * (target - pose_i.p_world);
  const auto p = cam.project(pc);
  if (!p) return std::nullopt;
  const Eigen::Vector2d c(cam.cx(), cam.cy());
  YawFromImages r;
  r.predicted_px = (*p - c).norm();
  if (r.predicted_px < 20) return std::nullopt;

  // Where the images put it: j's centre mapped into i.
  const auto sim = photo_similarity(image_i, image_j, min_inliers);
  if (!sim) return std::nullopt;
  r.inliers = sim->inliers;
  const Eigen::Vector2d mi = sim->b_to_a * Eigen::Vector3d((image_j.cols - 1) / 2.0, (image_j.rows - 1) / 2.0, 1);
  // Rotating the camera by +d about its z axis turns image directions by -d (u right, v down
  // is a right-handed frame with z forward), so d = angle(p) - angle(m).
  const Eigen::Vector2d dp = *p - c, dm = mi - c;
  double d = std::atan2(dp.y(), dp.x()) - std::atan2(dm.y(), dm.x());
  d = std::atan2(std::sin(d), std::cos(d));
  r.correction_deg = d * 180 / M_PI;
  return r;
}

}  // namespace skyfix
