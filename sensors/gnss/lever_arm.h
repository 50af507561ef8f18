// The lever arm: the offset from the GNSS antenna to the camera's centre, fixed in the body.
//
//   Eigen::Vector3d cam = camera_position(p_antenna_enu, q_world_body, lever_body);
//
// lever_body is in the body frame (FRD: x forward, y right, z down), metres, antenna -> camera;
// the camera is at p_antenna + R_world_body lever_body.
// An attitude error dR (rotation vector delta, |delta| = angle) moves the camera by
// (dR - I) R lever, whose length is 2 sin(angle / 2) |lever| at most (the error is largest when
// the rotation axis is perpendicular to the lever).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>

namespace skyfix {

Eigen::Vector3d camera_position(const Eigen::Vector3d& p_antenna_world, const Eigen::Quaterniond& q_world_body,
                                const Eigen::Vector3d& lever_body);

// The largest camera position error for any attitude error of at most `angle_rad` in total.
double lever_arm_error_bound(const Eigen::Vector3d& lever_body, double angle_rad);
// The same for an error of up to `per_axis_rad` in each of roll, pitch and yaw independently
// (the worst corner of the cube: a total angle of up to sqrt(3) per_axis, less when the axis
// meets the lever); found by searching the cube's corners and edges.
double lever_arm_error_bound_per_axis(const Eigen::Vector3d& lever_body, double per_axis_rad);

struct LeverArmErrorStats {
  double mean_m = 0, rms_m = 0, p95_m = 0, max_m = 0;
};
// Monte Carlo: roll, pitch and yaw errors drawn uniformly in [-per_axis_rad, per_axis_rad]
// around random attitudes; the camera position error's statistics over `samples` draws.
LeverArmErrorStats lever_arm_error_monte_carlo(const Eigen::Vector3d& lever_body, double per_axis_rad, int samples,
                                               std::uint64_t seed);

}  // namespace skyfix
