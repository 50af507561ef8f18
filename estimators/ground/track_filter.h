// A constant-velocity track of a point in 3D (the drone over the ground cameras): a Kalman
// filter on position and velocity, white-acceleration process noise, updated by triangulated
// positions with their covariance. It predicts through short occlusions and says so.
//
//   TrackFilter f(TrackFilterOptions{});
//   f.update(t, p.position, p.covariance);    // a triangulated detection
//   TrackEstimate e = f.estimate(t);          // any time: e.status ok / occluded / lost
//
// Status at time t: `ok` within `occluded_after_s` of the last accepted update; `occluded`
// (predicted, its covariance growing) until `lost_after_s`; then `lost`, and the next update
// starts a new track. An update whose Mahalanobis distance from the prediction exceeds
// `gate_chi2` (3 degrees of freedom) is rejected and counted (a wrong pairing, a reflection),
// unless the track is lost.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "skyfix/core/params/params.h"

namespace skyfix {

struct TrackFilterOptions {
  double accel_sigma_mps2 = 3.0;  // white acceleration, 1-sigma (a small multirotor's manoeuvres)
  double occluded_after_s = 0.1;  // no update for longer: predicted, flagged occluded
  double lost_after_s = 2.0;      // no update for longer: lost
  double gate_chi2 = 16.27;       // 99.9 % for 3 degrees of freedom
  template <class O>
  static void declare_fields(Schema<O>& s);
  static void declare(Schema<TrackFilterOptions>& s) { declare_fields(s); }
  void validate(std::vector<std::string>& problems) const {
    if (lost_after_s <= occluded_after_s) problems.push_back("lost_after_s must be above occluded_after_s");
  }
};

enum class TrackStatus { kNone, kOk, kOccluded, kLost };
const char* to_string(TrackStatus s);

struct TrackEstimate {
  TrackStatus status = TrackStatus::kNone;
  Eigen::Vector3d position = Eigen::Vector3d::Constant(NAN), velocity = Eigen::Vector3d::Constant(NAN);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Constant(NAN);  // of the position, m^2
  double since_update_s = NAN;
};

class TrackFilter {
 public:
  explicit TrackFilter(const TrackFilterOptions& o = {}) : o_(o) {}
  // Returns false when the update was gated out (counted in rejected()).
  bool update(double t_s, const Eigen::Vector3d& position, const Eigen::Matrix3d& covariance);
  TrackEstimate estimate(double t_s) const;
  int rejected() const { return rejected_; }
  int tracks_started() const { return started_; }

 private:
  void predict_to(double t_s, Eigen::Matrix<double, 6, 1>& x, Eigen::Matrix<double, 6, 6>& P) const;
  TrackFilterOptions o_;
  bool have_ = false;
  double t_ = 0, t_update_ = 0;
  Eigen::Matrix<double, 6, 1> x_ = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> P_ = Eigen::Matrix<double, 6, 6>::Identity();
  int rejected_ = 0, started_ = 0;
};

template <class O>
void TrackFilterOptions::declare_fields(Schema<O>& s) {
  using T = TrackFilterOptions;
  s.template param<double>("accel_sigma_mps2", &T::accel_sigma_mps2)
      .range(1e-3, 100)
      .unit("m/s^2")
      .doc("white acceleration of the constant-velocity model, 1-sigma (a small multirotor's manoeuvres)");
  s.template param<double>("occluded_after_s", &T::occluded_after_s)
      .range(1e-3, 60)
      .unit("s")
      .doc("no point for longer: the track is predicted and flagged \"occluded\"");
  s.template param<double>("lost_after_s", &T::lost_after_s)
      .range(1e-3, 600)
      .unit("s")
      .doc("no point for longer: \"lost\"; the next point starts a new track");
  s.template param<double>("gate_chi2", &T::gate_chi2)
      .range(1, 1000)
      .doc("a point farther from the prediction (Mahalanobis squared, 3 dof) is rejected and counted");
}

}  // namespace skyfix
