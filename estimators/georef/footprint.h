// Ground footprints: where a camera's image border meets the ground (a flat plane or a DEM),
// and how much two footprints overlap.
//
//   Footprint f = ground_footprint(*camera, pose, flat_ground(158.5));
//   double a = f.area_m2;   double o = overlap_fraction(f, g);
//
// Frames: world = local ENU metres (z up); the camera frame is OpenCV's (x right, y down,
// z along the optical axis). A border pixel's ray, R_world_camera * unproject(px), meets the
// ground at the first t > 0 with z(t) = ground(x(t), y(t)): on a flat plane directly, on a
// DEM by fixed-point iteration (the height under the current point, until it moves by less
// than 1 cm). A ray at or above the horizon, or one that leaves the DEM, makes the footprint
// invalid, with the reason.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "skyfix/sensors/camera/camera_model.h"

namespace skyfix {

struct CameraPose {
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();                   // camera centre, ENU m
  Eigen::Quaterniond q_world_camera = Eigen::Quaterniond::Identity();  // ENU <- camera (OpenCV)
};

// Ground height (world z, metres) under a world point (x east, y north); nullopt: unknown there.
using GroundHeight = std::function<std::optional<double>(double east, double north)>;
GroundHeight flat_ground(double z);

struct Footprint {
  bool valid = false;
  std::string problem;                // why not valid
  std::vector<Eigen::Vector3d> ring;  // ground points along the border, clockwise from the top-left corner
  double area_m2 = 0;                 // of the ring's horizontal projection
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // where the principal ray meets the ground
};

// The ray through `pixel` meets the ground; nullopt when it does not (problem says why).
std::optional<Eigen::Vector3d> ground_point(const CameraModel& camera, const CameraPose& pose,
                                            const GroundHeight& ground, const Eigen::Vector2d& pixel,
                                            std::string* problem = nullptr);
// `per_edge` points per image edge (the corners included), so that lens distortion bends
// the ring as it bends the image.
Footprint ground_footprint(const CameraModel& camera, const CameraPose& pose, const GroundHeight& ground,
                           int per_edge = 8);

// Area of a polygon's horizontal projection (shoelace): signed, positive when the ring runs
// counter-clockwise seen from above (east, then north); polygon_area is its magnitude.
double signed_polygon_area(const std::vector<Eigen::Vector3d>& ring);
double polygon_area(const std::vector<Eigen::Vector3d>& ring);
// Area of (a intersect b) / area of a, for convex footprints; 0 when either is invalid.
double overlap_fraction(const Footprint& a, const Footprint& b);

// A camera's attitude from aerospace angles (degrees; yaw a compass heading):
//   gimbal: yaw, pitch, roll of the camera itself, DJI style (pitch -90 = straight down,
//           image top toward the yaw)
//   body:   the vehicle's attitude, and the camera fixed in it by q_body_camera (for a
//           downward camera, downward_camera_mount())
Eigen::Quaterniond camera_attitude_from_gimbal(double yaw_deg, double pitch_deg, double roll_deg);
Eigen::Quaterniond camera_attitude_from_body(const Eigen::Quaterniond& q_world_body,
                                             const Eigen::Quaterniond& q_body_camera);

}  // namespace skyfix
