#include "skyfix/estimators/odometry/naive_odometry.h"

#include <opencv2/calib3d.hpp>

#include <cmath>
#include <string>

namespace skyfix {

msg::Displacement naive_displacement(const std::vector<cv::Point2f>& previous, const std::vector<cv::Point2f>& current,
                                     const CameraModel& camera, double heading_deg, double height_m, double ransac_px,
                                     int min_inliers) {
  msg::Displacement d;
  d.matches = static_cast<int>(std::min(previous.size(), current.size()));
  d.heading_deg = heading_deg;
  if (d.matches < std::max(4, min_inliers)) {
    d.reason = "too few tracked points (" + std::to_string(d.matches) + ")";
    return d;
  }
  std::vector<unsigned char> mask;
  const cv::Mat H = cv::findHomography(current, previous, cv::RANSAC, ransac_px, mask, 2000, 0.995);
  if (H.empty()) {
    d.reason = "no homography";
    return d;
  }
  for (unsigned char m : mask) d.inliers += m != 0;
  if (d.inliers < min_inliers) {
    d.reason = "too few inliers (" + std::to_string(d.inliers) + ")";
    return d;
  }
  // The ground under the current camera (its principal point) in the previous image: the
  // camera moved there from the previous principal point.
  const cv::Matx33d h(H);
  const cv::Vec3d c(camera.cx(), camera.cy(), 1), p = h * c;
  const double dx = p[0] / p[2] - c[0], dy = p[1] / p[2] - c[1];
  const double scale = height_m / (0.5 * (camera.fx() + camera.fy()));
  const double forward = -dy * scale, right = dx * scale;
  const double psi = heading_deg * M_PI / 180;  // compass, clockwise from north
  d.delta_enu = Eigen::Vector3d(forward * std::sin(psi) + right * std::cos(psi),
                                forward * std::cos(psi) - right * std::sin(psi), 0);
  const double var = std::pow(0.1 * d.delta_enu.norm(), 2) + 1e-4;
  d.covariance = Eigen::Vector3d(var, var, var).asDiagonal();
  d.valid = true;
  return d;
}

}  // namespace skyfix
