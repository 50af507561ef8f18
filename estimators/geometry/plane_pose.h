// A camera's pose from the homography between its image and a plane (Zhang 2000, sec. 3.1;
// Hartley & Zisserman 2nd ed., sec. 8.8).
//
//   Eigen::Matrix3d M = ...;  // image px -> plane metres (E, N), homogeneous
//   auto p = pose_from_plane_homography(M, fx, fy, cx, cy);
//   if (p) p->q_world_camera, p->centre.z() (height above the plane)
//
// A pinhole camera sees the plane z = 0 through x ~ K [r1 r2 t] (X, Y, 1)^T, where
// R = [r1 r2 r3] = R_camera_world and t = -R C. So B = K^-1 M^-1 = lambda [r1 r2 t]: lambda from
// the lengths of B's first two columns (their mean), its sign such that the camera is above the
// plane (centre z > 0, the plane's frame right-handed with z up, as ENU is), r3 = r1 x r2, and
// R the nearest rotation to [r1 r2 r3] (SVD).
//
// The tilt is seen through the homography's perspective part (the change of scale across the
// image), so it is as good as that part: the narrower the lens, the more it rests on the
// matches near the frame's edges. `column_ratio` (|b1| / |b2|, 1 for an exact homography of a
// distortion-free pinhole camera) and `orthogonality` (|cos| of the angle between b1 and b2)
// say how far M is from such a homography.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>

namespace skyfix {

struct PlanePose {
  Eigen::Quaterniond q_world_camera = Eigen::Quaterniond::Identity();  // plane frame <- camera (x right, y down, z optical axis)
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();                    // camera centre in the plane frame
  double column_ratio = 1;
  double orthogonality = 0;
};

// nullopt when M is singular or the focal lengths are not positive.
std::optional<PlanePose> pose_from_plane_homography(const Eigen::Matrix3d& image_to_plane, double fx, double fy,
                                                    double cx, double cy);

// The image -> plane homography of a camera at `centre` with orientation q_world_camera (the
// inverse problem: tests and simulation).
Eigen::Matrix3d plane_homography_of_pose(const Eigen::Quaterniond& q_world_camera, const Eigen::Vector3d& centre,
                                         double fx, double fy, double cx, double cy);

}  // namespace skyfix
