#include "skyfix/core/geo/frames.h"

#include <algorithm>
#include <cmath>

#include "skyfix/core/geo/geodesy.h"

namespace skyfix::geo {

Eigen::Matrix3d rotation_enu_from_ned() {
  Eigen::Matrix3d r;
  r << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  return r;
}

Eigen::Quaterniond attitude_from_ypr_deg(double yaw_deg, double pitch_deg, double roll_deg) {
  const double d = M_PI / 180;
  const Eigen::Matrix3d r_ned_body = (Eigen::AngleAxisd(yaw_deg * d, Eigen::Vector3d::UnitZ()) *
                                      Eigen::AngleAxisd(pitch_deg * d, Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(roll_deg * d, Eigen::Vector3d::UnitX()))
                                         .toRotationMatrix();
  return Eigen::Quaterniond(rotation_enu_from_ned() * r_ned_body).normalized();
}

Eigen::Vector3d ypr_deg_from_attitude(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d r = rotation_enu_from_ned().transpose() * q.toRotationMatrix();  // R_ned_body
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double d = 180 / M_PI;
  return {wrap_360(yaw * d), pitch * d, roll * d};
}

Eigen::Quaterniond attitude_from_px4(double w, double x, double y, double z) {
  const Eigen::Quaterniond q_ned_frd(w, x, y, z);
  return Eigen::Quaterniond(rotation_enu_from_ned() * q_ned_frd.normalized().toRotationMatrix()).normalized();
}

Eigen::Quaterniond ned_attitude(const Eigen::Quaterniond& q_enu_body) {
  return Eigen::Quaterniond(rotation_enu_from_ned().transpose() * q_enu_body.normalized().toRotationMatrix())
      .normalized();
}

}  // namespace skyfix::geo
