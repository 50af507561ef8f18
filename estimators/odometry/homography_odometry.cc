#include "skyfix/estimators/odometry/homography_odometry.h"

#include <opencv2/calib3d.hpp>

#include <cmath>

#include "skyfix/core/geo/geodesy.h"

namespace skyfix {

double camera_heading_deg(const Eigen::Quaterniond& q_world_camera) {
  const Eigen::Vector3d up = q_world_camera * Eigen::Vector3d(0, -1, 0);  // image up
  return geo::enu_yaw_rad_to_heading_deg(std::atan2(up.y(), up.x()));
}

LevelMatches level_matches(const std::vector<cv::Point2f>& previous, const std::vector<cv::Point2f>& current,
                           const CameraModel& camera, const Eigen::Quaterniond& q_before,
                           const Eigen::Quaterniond& q_after, const HomographyOdometryOptions& o) {
  LevelMatches m;
  m.matches = static_cast<int>(std::min(previous.size(), current.size()));
  m.heading_deg = camera_heading_deg(q_after);
  // 1. De-rotated, level, north-aligned image points.
  std::vector<cv::Point2d> up, uc;
  up.reserve(m.matches);
  uc.reserve(m.matches);
  const double max_angle_cos = o.max_ray_angle_deg > 0 ? std::cos(o.max_ray_angle_deg * M_PI / 180) : 0;
  // 0: used, 1: at or above the horizon, 2: too far off the vertical.
  auto level = [&](const cv::Point2f& p, const Eigen::Quaterniond& q, cv::Point2d& u) {
    const Eigen::Vector3d r = q * camera.unproject({p.x, p.y});
    if (r.z() > -0.05) return 1;
    if (max_angle_cos > 0 && -r.z() < max_angle_cos * r.norm()) return 2;
    u = {r.x() / -r.z(), r.y() / -r.z()};
    return 0;
  };
  for (int i = 0; i < m.matches; ++i) {
    cv::Point2d a, b;
    const int ka = level(previous[i], q_before, a), kb = ka ? ka : level(current[i], q_after, b);
    if (!ka && !kb) {
      up.push_back(a);
      uc.push_back(b);
    }
    m.beyond_cone += ka == 2 || kb == 2;
  }
  if (static_cast<int>(up.size()) < std::max(4, o.min_inliers)) {
    m.reason = "too few tracked points (" + std::to_string(up.size()) + ")";
    return m;
  }
  // 2. RANSAC homography in level coordinates.
  std::vector<unsigned char> mask;
  const double focal = 0.5 * (camera.fx() + camera.fy());
  const cv::Mat H = cv::findHomography(up, uc, cv::RANSAC, o.ransac_px / focal, mask, 2000, 0.999);
  if (H.empty()) {
    m.reason = "no homography";
    return m;
  }
  for (std::size_t i = 0; i < up.size(); ++i)
    if (mask[i]) {
      m.previous.emplace_back(up[i].x, up[i].y);
      m.current.emplace_back(uc[i].x, uc[i].y);
    }
  if (static_cast<int>(m.previous.size()) < o.min_inliers) {
    m.reason = "too few inliers (" + std::to_string(m.previous.size()) + ")";
    return m;
  }
  // The similarity's scale, u_cur ~ s u_prev + t: s = h_prev / h_cur.
  Eigen::Vector2d mp = Eigen::Vector2d::Zero(), mc = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < m.previous.size(); ++i) {
    mp += m.previous[i];
    mc += m.current[i];
  }
  mp /= double(m.previous.size());
  mc /= double(m.previous.size());
  double sxx = 0, sxy = 0, cross = 0;
  for (std::size_t i = 0; i < m.previous.size(); ++i) {
    const Eigen::Vector2d a = m.previous[i] - mp, b = m.current[i] - mc;
    sxx += a.squaredNorm();
    sxy += a.dot(b);
    cross += a.x() * b.y() - a.y() * b.x();
  }
  if (sxx > 0 && sxy > 0) m.scale_ratio = sxy / sxx;
  if (sxx > 0) m.rotation_deg = std::atan2(cross, sxy) * 180 / M_PI;
  return m;
}

Eigen::Quaterniond YawCheck::corrected(const Eigen::Quaterniond& q) const {
  if (offset_deg_ == 0) return q;
  return Eigen::Quaterniond(Eigen::AngleAxisd(offset_deg_ * M_PI / 180, Eigen::Vector3d::UnitZ())) * q;
}

bool YawCheck::contradicts(const LevelMatches& m) {
  if (check_deg_ <= 0 || !m.reason.empty() || !std::isfinite(m.rotation_deg) || std::abs(m.rotation_deg) <= check_deg_)
    return false;
  ++contradictions_;
  // Level points of the current frame are rotated by rotation_deg: its yaw is that much too
  // far counter-clockwise (ENU), so turn it back.
  if (correct_) offset_deg_ = std::remainder(offset_deg_ - m.rotation_deg, 360.0);
  return true;
}

msg::Displacement metric_displacement(const LevelMatches& m, double hp, double hc, double height_sigma_m,
                                      const HomographyOdometryOptions& o) {
  msg::Displacement d;
  d.matches = m.matches;
  d.heading_deg = m.heading_deg;
  d.scale_ratio = m.scale_ratio;
  if (!m.reason.empty()) {
    d.reason = m.reason;
    return d;
  }
  if (hp < o.min_height_m || hc < o.min_height_m) {
    d.reason = "height above ground below min_height_m";
    return d;
  }
  // 3. d_i = h_prev u_prev,i - h_cur u_cur,i; d = mean.
  const double n = double(m.previous.size());
  d.inliers = static_cast<int>(m.previous.size());
  Eigen::Vector2d mean = Eigen::Vector2d::Zero(), uc = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < m.previous.size(); ++i) {
    mean += hp * m.previous[i] - hc * m.current[i];
    uc += m.current[i];
  }
  mean /= n;
  uc /= n;
  Eigen::Matrix2d spread = Eigen::Matrix2d::Zero();
  for (std::size_t i = 0; i < m.previous.size(); ++i) {
    const Eigen::Vector2d e = hp * m.previous[i] - hc * m.current[i] - mean;
    spread += e * e.transpose();
  }
  spread /= std::max(1.0, n - 1);
  // 4. Covariance: tracking spread, the height through the mean level point, attitude noise.
  const double att = o.attitude_sigma_deg * M_PI / 180;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  cov.topLeftCorner<2, 2>() = spread / n + height_sigma_m * height_sigma_m * uc * uc.transpose() +
                              Eigen::Matrix2d::Identity() * std::pow(hc * att, 2) * 2;
  cov(2, 2) = 2 * height_sigma_m * height_sigma_m;
  d.delta_enu = Eigen::Vector3d(mean.x(), mean.y(), hc - hp);
  d.covariance = cov;
  d.valid = true;
  return d;
}

msg::Displacement homography_displacement(const std::vector<cv::Point2f>& previous,
                                          const std::vector<cv::Point2f>& current, const CameraModel& camera,
                                          const FrameGeometry& before, const FrameGeometry& after,
                                          const HomographyOdometryOptions& o) {
  return metric_displacement(
      level_matches(previous, current, camera, before.q_world_camera, after.q_world_camera, o), before.height_m,
      after.height_m, o.height_sigma_m, o);
}

double HeightFilter::update(double baro, double scale_ratio, double dt_s) {
  if (!have_ || tau_ <= 0) {
    h_ = baro;
    sigma_eff_ = sigma_;
    have_ = true;
    return h_;
  }
  const double a = std::exp(-std::max(0.0, dt_s) / tau_);
  const double predicted = std::isfinite(scale_ratio) && scale_ratio > 0 ? h_ / scale_ratio : h_;
  h_ = a * predicted + (1 - a) * baro;
  sigma_eff_ = sigma_ * std::sqrt((1 - a) / (1 + a));
  return h_;
}

void DeadReckoning::anchor(const Eigen::Vector3d& position, const Eigen::Matrix3d& covariance) {
  anchored_ = true;
  anchor_ = position_ = position;
  sum_ = covariance;
  distance_m_ = 0;
}

Eigen::Vector2d coast_direction(double h0, double h1) {
  auto unit = [](double h) {
    const double yaw = geo::heading_deg_to_enu_yaw_rad(h);
    return Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
  };
  return 0.5 * (unit(h0) + unit(h1));
}

void CourseSpeeds::add(double course_deg, double speed_mps) {
  seen_.emplace_back(course_deg, speed_mps);
  if (seen_.size() > keep_) seen_.erase(seen_.begin());
}

double CourseSpeeds::speed(double course_deg) const {
  double w_sum = 0, ws_sum = 0;
  for (const auto& [c, v] : seen_) {
    const double z = std::remainder(course_deg - c, 360.0) / kernel_deg_;
    const double w = std::exp(-0.5 * z * z);
    w_sum += w;
    ws_sum += w * v;
  }
  return w_sum < std::exp(-0.5 * 3 * 3) ? NAN : ws_sum / w_sum;
}

void DeadReckoning::add(const msg::Displacement& d, double coast_sigma_mps, const std::optional<CoastHeadings>& headings) {
  if (d.valid) {
    position_ += d.delta_enu;
    sum_ += d.covariance;
    distance_m_ += d.delta_enu.head<2>().norm();
    if (d.dt_s > 0) {
      velocity_ = d.delta_enu / d.dt_s;
      const Eigen::Vector2d v = velocity_.head<2>();
      if (v.norm() > 0) courses_.add(geo::enu_yaw_rad_to_heading_deg(std::atan2(v.y(), v.x())), v.norm());
    }
    return;
  }
  Eigen::Vector3d step = velocity_ * d.dt_s;
  if (headings) {
    const double last = velocity_.head<2>().norm();
    auto velocity_on = [&](double heading_deg) -> Eigen::Vector2d {
      const double s = courses_.speed(heading_deg);
      return (std::isfinite(s) ? s : last) * coast_direction(heading_deg, heading_deg);  // the unit vector
    };
    step.head<2>() = 0.5 * d.dt_s * (velocity_on(headings->before_deg) + velocity_on(headings->after_deg));
  }
  position_ += step;
  sum_ += Eigen::Matrix3d::Identity() * std::pow(coast_sigma_mps * d.dt_s, 2);
  distance_m_ += step.head<2>().norm();
  ++coasted_;
}

Eigen::Matrix3d DeadReckoning::covariance() const {
  const Eigen::Vector2d r = (position_ - anchor_).head<2>();
  const Eigen::Vector3d perp(-r.y(), r.x(), 0);
  return sum_ + heading_sigma_rad_ * heading_sigma_rad_ * perp * perp.transpose();
}

}  // namespace skyfix
