#include "skyfix/estimators/georef/yaw_check.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace skyfix {
namespace {

// Gray, at most `max_side` pixels on its long side; returns the scale applied.
double prepare(const cv::Mat& in, cv::Mat& out, int max_side) {
  cv::Mat gray;
  if (in.channels() == 3)
    cv::cvtColor(in, gray, cv::COLOR_BGR2GRAY);
  else
    gray = in;
  const double s = std::min(1.0, double(max_side) / std::max(in.cols, in.rows));
  if (s < 1)
    cv::resize(gray, out, {}, s, s, cv::INTER_AREA);
  else
    out = gray;
  return s;
}

}  // namespace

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
  cv::Mat a, b;
  const double sa = prepare(image_i, a, 1000), sb = prepare(image_j, b, 1000);
  auto orb = cv::ORB::create(3000);
  std::vector<cv::KeyPoint> ka, kb;
  cv::Mat da, db;
  orb->detectAndCompute(a, cv::noArray(), ka, da);
  orb->detectAndCompute(b, cv::noArray(), kb, db);
  if (da.empty() || db.empty()) return std::nullopt;
  cv::BFMatcher matcher(cv::NORM_HAMMING, true);
  std::vector<cv::DMatch> m;
  matcher.match(db, da, m);
  if (static_cast<int>(m.size()) < min_inliers) return std::nullopt;
  std::vector<cv::Point2f> pb, pa;
  for (const auto& x : m) {
    pb.push_back(kb[x.queryIdx].pt);
    pa.push_back(ka[x.trainIdx].pt);
  }
  cv::Mat inliers;
  const cv::Mat s = cv::estimateAffinePartial2D(pb, pa, inliers, cv::RANSAC, 4.0, 5000, 0.999);
  if (s.empty()) return std::nullopt;
  r.inliers = cv::countNonZero(inliers);
  if (r.inliers < min_inliers) return std::nullopt;
  const double cjx = (image_j.cols - 1) / 2.0 * sb, cjy = (image_j.rows - 1) / 2.0 * sb;
  const Eigen::Vector2d mi((s.at<double>(0, 0) * cjx + s.at<double>(0, 1) * cjy + s.at<double>(0, 2)) / sa,
                           (s.at<double>(1, 0) * cjx + s.at<double>(1, 1) * cjy + s.at<double>(1, 2)) / sa);
  // Rotating the camera by +d about its z axis turns image directions by -d (u right, v down
  // is a right-handed frame with z forward), so d = angle(p) - angle(m).
  const Eigen::Vector2d dp = *p - c, dm = mi - c;
  double d = std::atan2(dp.y(), dp.x()) - std::atan2(dm.y(), dm.x());
  d = std::atan2(std::sin(d), std::cos(d));
  r.correction_deg = d * 180 / M_PI;
  return r;
}

}  // namespace skyfix
