#include "skyfix/estimators/geometry/terrain_pose.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <cmath>

namespace skyfix {
namespace {

Eigen::Vector3d centre_of(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  cv::cv2eigen(R, r);
  cv::cv2eigen(tvec, t);
  return -r.transpose() * t;
}

}  // namespace

std::optional<TerrainPose> pose_from_ground_points(const std::vector<Eigen::Vector2d>& image_px,
                                                   const std::vector<Eigen::Vector3d>& ground, double fx, double fy,
                                                   double cx, double cy, const Eigen::Quaterniond& initial_q,
                                                   const Eigen::Vector3d& initial_centre, const TerrainPoseOptions& o) {
  const int n = static_cast<int>(image_px.size());
  if (n < std::max(4, o.min_inliers) || ground.size() != image_px.size()) return std::nullopt;
  std::vector<cv::Point3d> obj(n);
  std::vector<cv::Point2d> img(n);
  for (int i = 0; i < n; ++i) {
    obj[i] = {ground[i].x(), ground[i].y(), ground[i].z()};
    img[i] = {image_px[i].x(), image_px[i].y()};
  }
  const cv::Matx33d K(fx, 0, cx, 0, fy, cy, 0, 0, 1);
  // The initial pose as OpenCV's: x_cam = R_cw X + t, t = -R_cw C.
  const Eigen::Matrix3d r_cw = initial_q.conjugate().toRotationMatrix();
  const Eigen::Vector3d t0 = -r_cw * initial_centre;
  cv::Mat R0, rvec, tvec;
  cv::eigen2cv(r_cw, R0);
  cv::Rodrigues(R0, rvec);
  tvec = (cv::Mat_<double>(3, 1) << t0.x(), t0.y(), t0.z());
  std::vector<int> idx;
  if (!cv::solvePnPRansac(obj, img, K, cv::noArray(), rvec, tvec, true, o.iterations, static_cast<float>(o.threshold_px),
                          o.confidence, idx, cv::SOLVEPNP_ITERATIVE) ||
      static_cast<int>(idx.size()) < o.min_inliers)
    return std::nullopt;
  std::vector<cv::Point3d> in_obj;
  std::vector<cv::Point2d> in_img;
  auto collect = [&] {
    in_obj.clear(), in_img.clear(), idx.clear();
    std::vector<cv::Point2d> proj;
    cv::projectPoints(obj, rvec, tvec, K, cv::noArray(), proj);
    for (int i = 0; i < n; ++i)
      if (cv::norm(proj[i] - img[i]) <= o.threshold_px) idx.push_back(i), in_obj.push_back(obj[i]), in_img.push_back(img[i]);
  };
  // Refine on the inliers, then take the inliers of the refined pose and refine once more.
  for (int pass = 0; pass < 2; ++pass) {
    collect();
    if (static_cast<int>(idx.size()) < o.min_inliers) return std::nullopt;
    cv::solvePnPRefineLM(in_obj, in_img, K, cv::noArray(), rvec, tvec);
  }
  collect();
  const int m = static_cast<int>(idx.size());
  if (m < o.min_inliers) return std::nullopt;
  TerrainPose p;
  p.inliers.assign(n, 0);
  for (int i : idx) p.inliers[i] = 1;
  p.n_inliers = m;
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d r;
  cv::cv2eigen(R, r);
  p.q_world_camera = Eigen::Quaterniond(r.transpose()).normalized();
  p.centre = centre_of(rvec, tvec);
  double mean_z = 0;
  for (const auto& q : in_obj) mean_z += q.z / m;
  if (!(p.centre.z() > mean_z)) return std::nullopt;
  // Residuals and the Gauss-Newton covariance of (rvec, tvec), then of the centre.
  std::vector<cv::Point2d> proj;
  cv::Mat J;
  cv::projectPoints(in_obj, rvec, tvec, K, cv::noArray(), proj, J);
  double ss = 0;
  for (int i = 0; i < m; ++i) ss += std::pow(cv::norm(proj[i] - in_img[i]), 2);
  p.rms_px = std::sqrt(ss / m);
  const int dof = std::max(1, 2 * m - 6);
  Eigen::MatrixXd Je;
  cv::cv2eigen(J.colRange(0, 6), Je);
  const Eigen::Matrix<double, 6, 6> JtJ = Je.transpose() * Je;
  const Eigen::Matrix<double, 6, 6> cov6 = JtJ.inverse() * (ss / dof);
  if (cov6.allFinite()) {
    // dC/d(rvec, tvec) by central differences.
    Eigen::Matrix<double, 3, 6> D;
    for (int k = 0; k < 6; ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(k < 3 ? rvec.at<double>(k) : tvec.at<double>(k - 3)));
      cv::Mat ra = rvec.clone(), rb = rvec.clone(), ta = tvec.clone(), tb = tvec.clone();
      if (k < 3) ra.at<double>(k) += h, rb.at<double>(k) -= h;
      else ta.at<double>(k - 3) += h, tb.at<double>(k - 3) -= h;
      D.col(k) = (centre_of(ra, ta) - centre_of(rb, tb)) / (2 * h);
    }
    p.centre_covariance = D * cov6 * D.transpose();
  }
  return p;
}

}  // namespace skyfix
