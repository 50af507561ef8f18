// A camera's pose from image points and their 3D ground points (a map's points lifted to a
// DEM): the frame-to-map model over relief, where one homography cannot hold.
//
//   TerrainPoseOptions o;  o.threshold_px = 3;
//   auto p = pose_from_ground_points(image_px, ground_enu, fx, fy, cx, cy, initial, o);
//   if (p) p->centre (ENU, the ground points' frame), p->q_world_camera, p->inliers
//
// RANSAC over PnP (OpenCV's iterative solver started from `initial`, the pose the plane
// homography implies), then Levenberg-Marquardt on the inliers. The centre's covariance is
// the Gauss-Newton one, (J^T J)^-1 times the inliers' residual variance, carried from the
// rotation-translation parameters to the centre C = -R^T t by its Jacobian.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <vector>

namespace skyfix {

struct TerrainPoseOptions {
  double threshold_px = 4;  // inlier reprojection error, image pixels
  int iterations = 300;
  double confidence = 0.999;
  int min_inliers = 6;
};

struct TerrainPose {
  Eigen::Quaterniond q_world_camera = Eigen::Quaterniond::Identity();  // ENU <- camera (x right, y down, z optical)
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();                    // in the ground points' frame
  Eigen::Matrix3d centre_covariance = Eigen::Matrix3d::Constant(NAN);
  std::vector<unsigned char> inliers;  // per point
  int n_inliers = 0;
  double rms_px = NAN;  // of the inliers
};

// nullopt with fewer than min_inliers inliers, or a camera below the points' mean.
std::optional<TerrainPose> pose_from_ground_points(const std::vector<Eigen::Vector2d>& image_px,
                                                   const std::vector<Eigen::Vector3d>& ground, double fx, double fy,
                                                   double cx, double cy, const Eigen::Quaterniond& initial_q,
                                                   const Eigen::Vector3d& initial_centre, const TerrainPoseOptions& o);

}  // namespace skyfix
