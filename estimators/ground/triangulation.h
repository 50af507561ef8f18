// A point seen by two or more calibrated cameras: where it is in 3D, and how well that is known.
// The ground stereo tracker's geometry: cameras on the ground looking up at a drone.
//
//   std::vector<TriangulationView> v = {{cam0, pose0, px0}, {cam1, pose1, px1}};
//   TriangulatedPoint p = triangulate(v);
//   if (p.ok) ... p.position, p.covariance (m^2), p.reprojection_rms_px
//
// Any camera model (pinhole, fisheye: camera_model.h), since each pixel enters as the ray
// unproject() gives. Linear initialization: the point nearest every ray in the least-squares
// sense (sum of squared perpendicular distances, a 3 x 3 solve), then a Ceres refinement of
// the reprojection error in pixels (each view's sigma_px), and the covariance of the refined
// point from Ceres (the inverse of J^T J with the views' weights). A point behind a camera, or
// rays too close to parallel to fix the depth, is not ok, with the reason.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

#include "skyfix/core/params/params.h"
#include "skyfix/sensors/camera/camera_model.h"

namespace skyfix {

struct TriangulationView {
  std::shared_ptr<const CameraModel> camera;
  Eigen::Quaterniond q_world_camera = Eigen::Quaterniond::Identity();  // world <- camera (x right, y down, z forward)
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();                    // camera centre, world
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double sigma_px = 1;  // the detection's 1-sigma error
};

struct TriangulatedPoint {
  bool ok = false;
  std::string why;  // when not ok
  Eigen::Vector3d position = Eigen::Vector3d::Constant(NAN);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Constant(NAN);  // m^2
  double reprojection_rms_px = NAN;
  double max_ray_angle_deg = 0;  // the widest angle between two of its rays
};

struct TriangulationOptions {
  double min_ray_angle_deg = 1.0;  // below: the depth is not fixed
  bool refine = true;              // Ceres refinement of the linear point
  template <class O>
  static void declare_fields(Schema<O>& s);
};

TriangulatedPoint triangulate(const std::vector<TriangulationView>& views, const TriangulationOptions& o = {});

template <class O>
void TriangulationOptions::declare_fields(Schema<O>& s) {
  using T = TriangulationOptions;
  s.template param<bool>("refine", &T::refine).doc("Ceres refinement of the linear point (false: linear only)");
  s.template param<double>("min_ray_angle_deg", &T::min_ray_angle_deg)
      .range(0, 90)
      .unit("deg")
      .doc("the widest angle between two rays must reach this, or the depth is not fixed and the set is skipped");
}

}  // namespace skyfix
