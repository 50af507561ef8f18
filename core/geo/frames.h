// Attitude conventions at the boundary: autopilots and cameras speak NED/FRD Euler angles
// or quaternions; skyfix's Attitude is q_world_body with world = ENU, body = FRD.
//
// Euler angles are aerospace Z-Y-X: R_ned_body = Rz(yaw) * Ry(pitch) * Rx(roll), yaw being a
// compass heading. A camera looking straight down on a DJI gimbal has pitch = -90 degrees.
#pragma once

#include <Eigen/Geometry>

namespace skyfix::geo {

// R_enu_ned: swaps x/y and flips z.
Eigen::Matrix3d rotation_enu_from_ned();

// q_world(ENU)_body(FRD) from yaw (compass), pitch, roll in degrees.
Eigen::Quaterniond attitude_from_ypr_deg(double yaw_deg, double pitch_deg, double roll_deg);
// The inverse: [yaw (compass, [0, 360)), pitch, roll] in degrees.
Eigen::Vector3d ypr_deg_from_attitude(const Eigen::Quaterniond& q_enu_body);
// A PX4 attitude (q = [w, x, y, z], FRD body -> NED) as q_world(ENU)_body(FRD).
Eigen::Quaterniond attitude_from_px4(double w, double x, double y, double z);
// The inverse: q_NED_body(FRD) of a q_world(ENU)_body(FRD), as PX4 and MAVLink write attitudes.
Eigen::Quaterniond ned_attitude(const Eigen::Quaterniond& q_enu_body);

}  // namespace skyfix::geo
