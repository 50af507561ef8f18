#include "skyfix/estimators/ground/track_filter.h"

#include <Eigen/Dense>

#include <cmath>

namespace skyfix {

const char* to_string(TrackStatus s) {
  switch (s) {
    case TrackStatus::kNone: return "none";
    case TrackStatus::kOk: return "ok";
    case TrackStatus::kOccluded: return "occluded";
    case TrackStatus::kLost: return "lost";
  }
  return "unknown";
}

void TrackFilter::predict_to(double t_s, Eigen::Matrix<double, 6, 1>& x, Eigen::Matrix<double, 6, 6>& P) const {
  const double dt = t_s - t_;
  if (dt <= 0) return;
  Eigen::Matrix<double, 6, 6> F = Eigen::Matrix<double, 6, 6>::Identity();
  F.topRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * dt;
  // White acceleration: Q = q [dt^3/3 dt^2/2; dt^2/2 dt] per axis.
  const double q = o_.accel_sigma_mps2 * o_.accel_sigma_mps2;
  Eigen::Matrix<double, 6, 6> Q = Eigen::Matrix<double, 6, 6>::Zero();
  Q.topLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * q * dt * dt * dt / 3;
  Q.topRightCorner<3, 3>() = Q.bottomLeftCorner<3, 3>() = Eigen::Matrix3d::Identity() * q * dt * dt / 2;
  Q.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * q * dt;
  x = F * x;
  P = F * P * F.transpose() + Q;
}

bool TrackFilter::update(double t_s, const Eigen::Vector3d& z, const Eigen::Matrix3d& R) {
  const bool lost = !have_ || t_s - t_update_ > o_.lost_after_s;
  if (lost) {  // a new track: at the measurement, velocity unknown (1-sigma 5 m/s)
    x_.head<3>() = z, x_.tail<3>().setZero();
    P_.setZero();
    P_.topLeftCorner<3, 3>() = R;
    P_.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * 25;
    have_ = true, t_ = t_update_ = t_s;
    ++started_;
    return true;
  }
  Eigen::Matrix<double, 6, 1> x = x_;
  Eigen::Matrix<double, 6, 6> P = P_;
  predict_to(t_s, x, P);
  const Eigen::Vector3d y = z - x.head<3>();
  const Eigen::Matrix3d S = P.topLeftCorner<3, 3>() + R;
  const Eigen::LDLT<Eigen::Matrix3d> Sl(S);
  if (y.dot(Sl.solve(y)) > o_.gate_chi2) {
    ++rejected_;
    return false;
  }
  const Eigen::Matrix<double, 6, 3> K = P.leftCols<3>() * Sl.solve(Eigen::Matrix3d::Identity());
  x_ = x + K * y;
  Eigen::Matrix<double, 6, 6> I_KH = Eigen::Matrix<double, 6, 6>::Identity();
  I_KH.leftCols<3>() -= K;
  P_ = I_KH * P * I_KH.transpose() + K * R * K.transpose();  // Joseph form
  t_ = t_update_ = t_s;
  return true;
}

TrackEstimate TrackFilter::estimate(double t_s) const {
  TrackEstimate e;
  if (!have_) return e;
  e.since_update_s = t_s - t_update_;
  if (e.since_update_s > o_.lost_after_s) {
    e.status = TrackStatus::kLost;
    return e;
  }
  Eigen::Matrix<double, 6, 1> x = x_;
  Eigen::Matrix<double, 6, 6> P = P_;
  predict_to(t_s, x, P);
  e.status = e.since_update_s > o_.occluded_after_s ? TrackStatus::kOccluded : TrackStatus::kOk;
  e.position = x.head<3>(), e.velocity = x.tail<3>();
  e.covariance = P.topLeftCorner<3, 3>();
  return e;
}

}  // namespace skyfix
