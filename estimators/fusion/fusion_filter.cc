#include "skyfix/estimators/fusion/fusion_filter.h"

#include <Eigen/Cholesky>

#include <cmath>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/geo/geodesy.h"

namespace skyfix {
namespace {

constexpr int kP = 0, kV = 3, kPsi = 6, kBias = 7, kClone = 8, kGround = 11;
constexpr int kN = FusionFilter::kN;

double wrap(double a) { return std::remainder(a, 2 * M_PI); }

// Chi-square CDF for 1..3 degrees of freedom, in closed form.
double chi2_cdf(double x, int dof) {
  if (x <= 0) return 0;
  switch (dof) {
    case 1: return std::erf(std::sqrt(x / 2));
    case 2: return 1 - std::exp(-x / 2);
    default: return std::erf(std::sqrt(x / 2)) - std::sqrt(2 * x / M_PI) * std::exp(-x / 2);
  }
}

}  // namespace

double FusionFilter::chi2_quantile(double p, int dof) {
  if (dof < 1 || dof > 3) throw Error("chi2_quantile: dof must be 1, 2 or 3");
  double lo = 0, hi = 200;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (chi2_cdf(mid, dof) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

FusionFilter::FusionFilter(const FusionOptions& o) : o_(o) {
  gate_[0] = 0;
  for (int k = 1; k <= 3; ++k) gate_[k] = chi2_quantile(o_.gate_probability, k);
}

void FusionFilter::add_odometry(Timestamp t, const msg::Displacement& d) { add(t, Odometry{d}); }

void FusionFilter::add_fix(Timestamp t, Source source, const PositionFix& fix) { add(t, Fix{source, fix}); }

void FusionFilter::add(Timestamp t, Measurement m) {
  const Timestamp window = static_cast<Timestamp>(o_.late_window_s * 1e9);
  if (history_.empty() || t >= s_.t) {
    history_.push_back({t, m, s_});
    apply(t, m);
  } else if (t >= s_.t - window && t >= history_.front().t) {
    // Roll back to the state before the first later measurement and replay.
    std::size_t i = 0;
    while (i < history_.size() && history_[i].t <= t) ++i;
    s_ = history_[i].before;
    std::deque<Entry> later(history_.begin() + static_cast<std::ptrdiff_t>(i), history_.end());
    history_.erase(history_.begin() + static_cast<std::ptrdiff_t>(i), history_.end());
    history_.push_back({t, m, s_});
    apply(t, m);
    for (auto& e : later) {
      e.before = s_;
      history_.push_back(e);
      apply(e.t, e.m);
    }
    ++s_.counts.late_replayed;
  } else {
    ++s_.counts.late_dropped;
    s_.last_rejection = "older than late_window_s";
    return;
  }
  while (!history_.empty() && history_.front().t < s_.t - window) history_.pop_front();
}

void FusionFilter::apply(Timestamp t, const Measurement& m) {
  s_.last_rejection.clear();
  if (s_.initialized) predict(t);
  s_.t = std::max(s_.t, t);
  if (const auto* od = std::get_if<Odometry>(&m))
    apply_odometry(od->d);
  else {
    const auto& f = std::get<Fix>(m);
    apply_fix(f.source, f.fix);
  }
}

void FusionFilter::predict(Timestamp t) {
  const double dt = (t - s_.t) * 1e-9;
  if (dt <= 0) return;
  Mat F = Mat::Identity();
  F.block<3, 3>(kP, kV) = Eigen::Matrix3d::Identity() * dt;
  Mat Q = Mat::Zero();
  const double q = o_.accel_psd;
  Q.block<3, 3>(kP, kP) = Eigen::Matrix3d::Identity() * q * dt * dt * dt / 3;
  Q.block<3, 3>(kP, kV) = Q.block<3, 3>(kV, kP) = Eigen::Matrix3d::Identity() * q * dt * dt / 2;
  Q.block<3, 3>(kV, kV) = Eigen::Matrix3d::Identity() * q * dt;
  Q(kPsi, kPsi) = o_.heading_rate_psd * dt;
  Q(kBias, kBias) = o_.bias_psd * dt;
  Q(kGround, kGround) = o_.ground_psd * s_.x.segment<2>(kV).norm() * dt;
  s_.x = F * s_.x;
  s_.P = F * s_.P * F.transpose() + Q;
  s_.t = t;
}

template <int M>
double FusionFilter::mahalanobis2(const Eigen::Matrix<double, M, 1>& nu, const Eigen::Matrix<double, M, kN>& H,
                                  const Eigen::Matrix<double, M, M>& R) const {
  const Eigen::Matrix<double, M, M> S = H * s_.P * H.transpose() + R;
  return nu.dot(S.ldlt().solve(nu));
}

template <int M>
bool FusionFilter::update(const Eigen::Matrix<double, M, 1>& nu, const Eigen::Matrix<double, M, kN>& H,
                          const Eigen::Matrix<double, M, M>& R) {
  const Eigen::Matrix<double, M, M> S = H * s_.P * H.transpose() + R;
  const auto ldlt = S.ldlt();
  if (nu.dot(ldlt.solve(nu)) > gate_[M]) return false;
  const Eigen::Matrix<double, M, kN> HP = H * s_.P;
  const Eigen::Matrix<double, M, kN> SinvHP = ldlt.solve(HP);
  const Eigen::Matrix<double, kN, M> K = SinvHP.transpose();  // P H^T S^-1 (P, S symmetric)
  s_.x += K * nu;
  s_.x[kPsi] = wrap(s_.x[kPsi]);
  const Mat I_KH = Mat::Identity() - K * H;
  s_.P = I_KH * s_.P * I_KH.transpose() + K * R * K.transpose();  // Joseph form
  return true;
}

void FusionFilter::apply_odometry(const msg::Displacement& d) {
  ++s_.counts.odometry;
  if (std::isfinite(d.heading_deg)) s_.attitude_heading = geo::heading_deg_to_enu_yaw_rad(d.heading_deg);
  if (!s_.initialized) return;
  auto clone = [&] {
    s_.x.segment<3>(kClone) = s_.x.segment<3>(kP);
    s_.P.block<3, kN>(kClone, 0) = s_.P.block<3, kN>(kP, 0);
    s_.P.block<kN, 3>(0, kClone) = s_.P.block<kN, 3>(0, kP);
    s_.P.block<3, 3>(kClone, kClone) = s_.P.block<3, 3>(kP, kP);
    s_.clone_valid = true;
  };
  if (!d.valid) {
    ++s_.counts.odometry_invalid;
    s_.last_rejection = "odometry invalid: " + d.reason;
    clone();
    return;
  }
  // The attitude heading the displacement was rotated with: psi_att = psi + b.
  if (s_.attitude_heading) {
    Eigen::Matrix<double, 1, kN> H = Eigen::Matrix<double, 1, kN>::Zero();
    H(0, kPsi) = H(0, kBias) = 1;
    const double sig = o_.attitude_heading_sigma_deg * M_PI / 180;
    Eigen::Matrix<double, 1, 1> nu(wrap(*s_.attitude_heading - s_.x[kPsi] - s_.x[kBias])), R(sig * sig);
    update<1>(nu, H, R);
  }
  if (!s_.clone_valid) {
    clone();
    return;
  }
  // d = R(b) (p - c).
  const double b = s_.x[kBias], cb = std::cos(b), sb = std::sin(b);
  const Eigen::Vector3d r = s_.x.segment<3>(kP) - s_.x.segment<3>(kClone);
  Eigen::Matrix2d Rb;
  Rb << cb, -sb, sb, cb;
  Eigen::Matrix2d dRb;
  dRb << -sb, -cb, cb, -sb;
  Eigen::Matrix<double, 3, kN> H = Eigen::Matrix<double, 3, kN>::Zero();
  H.block<2, 2>(0, kP) = Rb;
  H.block<2, 2>(0, kClone) = -Rb;
  H.block<2, 1>(0, kBias) = dRb * r.head<2>();
  H(2, kP + 2) = 1;
  H(2, kClone + 2) = -1;
  Eigen::Vector3d pred;
  pred << Rb * r.head<2>(), r.z();
  const Eigen::Vector3d nu = d.delta_enu - pred;
  Eigen::Matrix3d R = d.covariance;
  if (!R.allFinite()) R = Eigen::Matrix3d::Identity();
  if (update<3>(nu, H, R)) {
    s_.odometry_reject_run = 0;
  } else {
    ++s_.counts.odometry_rejected;
    s_.last_rejection = "odometry failed the gate";
    if (++s_.odometry_reject_run >= o_.odometry_reset_after && d.dt_s > 0) {
      // The motion model is what failed: restart the velocity from the odometry.
      Eigen::Vector3d v;
      v << Rb.transpose() * d.delta_enu.head<2>(), d.delta_enu.z();
      s_.x.segment<3>(kV) = v / d.dt_s;
      s_.P.block<3, kN>(kV, 0).setZero();
      s_.P.block<kN, 3>(0, kV).setZero();
      s_.P.block<3, 3>(kV, kV) = R / (d.dt_s * d.dt_s) + Eigen::Matrix3d::Identity() * o_.accel_psd * d.dt_s;
      s_.x.segment<3>(kP) = s_.x.segment<3>(kClone) + v;
      s_.odometry_reject_run = 0;
      ++s_.counts.odometry_resets;
      s_.last_rejection = "odometry failed the gate " + std::to_string(o_.odometry_reset_after) +
                          " times in a row: velocity restarted from odometry";
    }
  }
  clone();
}

void FusionFilter::initialize(const PositionFix& fix) {
  s_.initialized = true;
  s_.clone_valid = false;
  s_.x.setZero();
  s_.P.setZero();
  s_.x.head<3>() = fix.enu;
  s_.P.topLeftCorner<3, 3>() = fix.covariance;
  s_.height_known = fix.has_height;
  if (!fix.has_height) s_.P(2, 2) = 1e4;
  s_.P.block<3, 3>(kV, kV) = Eigen::Matrix3d::Identity() * std::pow(o_.initial_speed_sigma_mps, 2);
  if (s_.attitude_heading) {
    s_.x[kPsi] = *s_.attitude_heading;
    s_.P(kPsi, kPsi) = std::pow(5 * M_PI / 180, 2);
  } else if (std::isfinite(fix.heading_rad)) {
    s_.x[kPsi] = fix.heading_rad;
    s_.P(kPsi, kPsi) = fix.heading_var;
  } else {
    s_.P(kPsi, kPsi) = M_PI * M_PI;
  }
  s_.P(kBias, kBias) = std::pow(o_.initial_bias_sigma_deg * M_PI / 180, 2);
  s_.P.block<3, 3>(kClone, kClone) = Eigen::Matrix3d::Identity() * 1e6;
  s_.P(kGround, kGround) = 1e8;  // unknown until learned or measured
  s_.ground_known = s_.ground_learned = s_.stated_checked = s_.ground_flagged = false;
  s_.agl_applied = 0;
}

bool FusionFilter::sources_agree(Source source, const PositionFix& fix) const {
  const auto& other = s_.last_fix[source == Source::kGnss ? 1 : 0];
  if (!other) return false;
  const double dt = std::abs(double(s_.t - other->first)) * 1e-9;
  if (dt > o_.agree_window_s) return false;
  // Both fixes' covariances, and the motion between them at the filter's speed.
  const double moved = s_.x.segment<2>(kV).norm() * dt;
  const Eigen::Matrix2d S = fix.covariance.topLeftCorner<2, 2>() + other->second.covariance.topLeftCorner<2, 2>() +
                            Eigen::Matrix2d::Identity() * (moved * moved + 1e-6);
  const Eigen::Vector2d d = (fix.enu - other->second.enu).head<2>();
  return d.dot(S.ldlt().solve(d)) <= gate_[2];
}

bool FusionFilter::reinitialize_if_locked_out(Source source, const PositionFix& fix) {
  if (o_.reinit_after <= 0 || !sources_agree(source, fix)) {
    s_.disagree_run = 0;
    return false;
  }
  if (++s_.disagree_run < o_.reinit_after) return false;
  // Start again from GNSS (it has a height) where it is the one at hand, else from visual GPS.
  const auto& g = s_.last_fix[0];
  const PositionFix& from = source == Source::kGnss ? fix : g ? g->second : fix;
  const auto heading = s_.attitude_heading;
  const FusionCounts counts = s_.counts;
  const Eigen::Vector3d v = s_.x.segment<3>(kV);
  const Eigen::Matrix3d Pv = s_.P.block<3, 3>(kV, kV);
  // The ground is the terrain's, not the filter's mistake: it is kept (its correlations with the
  // rest dropped), and with it the height when the fixes give none.
  const State before = s_;
  initialize(from);
  if (before.ground_known) {
    s_.x[kGround] = before.x[kGround];
    s_.P(kGround, kGround) = before.P(kGround, kGround);
    s_.ground_known = true;
    s_.ground_learned = before.ground_learned;
    s_.agl_applied = before.agl_applied;
    s_.ground_flagged = before.ground_flagged, s_.stated_checked = before.stated_checked;
    s_.ground_flag_m = before.ground_flag_m;
  }
  if (!s_.height_known && before.height_known) {
    s_.x[kP + 2] = before.x[kP + 2];
    s_.P(kP + 2, kP + 2) = before.P(kP + 2, kP + 2);
    s_.height_known = true;
  }
  s_.x.segment<3>(kV) = v;
  s_.P.block<3, 3>(kV, kV) = Pv + Eigen::Matrix3d::Identity() * std::pow(o_.initial_speed_sigma_mps, 2);
  s_.attitude_heading = heading;
  s_.counts = counts;
  ++s_.counts.reinitializations;
  s_.gnss_flagged = false;
  s_.gnss_reject_run = s_.gnss_agree_run = s_.disagree_run = 0;
  s_.last_vgps = s_.t;
  s_.last_rejection = "re-initialized: GNSS and visual GPS agree with each other, not with the filter";
  return true;
}

void FusionFilter::apply_vgps_height(const PositionFix& fix) {
  const bool agl = std::isfinite(fix.agl_m) && std::isfinite(fix.agl_var);
  const bool ground = std::isfinite(fix.ground_m) && std::isfinite(fix.ground_var);
  if (!agl) {
    if (fix.has_height && std::isfinite(fix.enu.z()) && std::isfinite(fix.covariance(2, 2))) {
      Eigen::Matrix<double, 1, kN> H = Eigen::Matrix<double, 1, kN>::Zero();
      H(0, kP + 2) = 1;
      Eigen::Matrix<double, 1, 1> nu(fix.enu.z() - s_.x[kP + 2]), Rz(fix.covariance(2, 2));
      if (update<1>(nu, H, Rz)) ++s_.counts.vgps_height;
      else ++s_.counts.vgps_height_rejected;
    }
    return;
  }
  auto start_ground = [&](double g, double var) {
    s_.x[kGround] = g;
    s_.P.row(kGround).setZero();
    s_.P.col(kGround).setZero();
    s_.P(kGround, kGround) = var;
    s_.ground_known = true;
  };
  // The map's ground (measured) first: it may start g, or it updates it.
  if (ground && !fix.ground_stated) {
    if (!s_.ground_known) {
      start_ground(fix.ground_m, fix.ground_var);
    } else {
      Eigen::Matrix<double, 1, kN> H = Eigen::Matrix<double, 1, kN>::Zero();
      H(0, kGround) = 1;
      Eigen::Matrix<double, 1, 1> nu(fix.ground_m - s_.x[kGround]), R(fix.ground_var);
      if (update<1>(nu, H, R)) ++s_.counts.ground;
      else ++s_.counts.ground_rejected;
    }
  }
  if (!s_.ground_known && s_.height_known) {
    // Learned: the ground is the height less the height above it (g and p_up then correlate).
    s_.x[kGround] = s_.x[kP + 2] - fix.agl_m;
    s_.P.row(kGround) = s_.P.row(kP + 2);
    s_.P.col(kGround) = s_.P.col(kP + 2);
    s_.P(kGround, kGround) = s_.P(kP + 2, kP + 2) + fix.agl_var;
    s_.ground_known = s_.ground_learned = true;
    s_.agl_applied = 1;
    ++s_.counts.vgps_agl;
    return;
  }
  if (!s_.ground_known && ground && fix.ground_stated) start_ground(fix.ground_m, fix.ground_var);  // nothing else
  if (!s_.ground_known) return;
  if (!s_.height_known) {
    // The first height from the ground and the height above it.
    s_.x[kP + 2] = s_.x[kGround] + fix.agl_m;
    s_.P.row(kP + 2) = s_.P.row(kGround);
    s_.P.col(kP + 2) = s_.P.col(kGround);
    s_.P(kP + 2, kP + 2) = s_.P(kGround, kGround) + fix.agl_var;
    s_.height_known = true;
    ++s_.counts.vgps_agl;
    return;
  }
  Eigen::Matrix<double, 1, kN> H = Eigen::Matrix<double, 1, kN>::Zero();
  H(0, kP + 2) = 1;
  H(0, kGround) = -1;
  Eigen::Matrix<double, 1, 1> nu(fix.agl_m - (s_.x[kP + 2] - s_.x[kGround])), R(fix.agl_var);
  if (update<1>(nu, H, R)) {
    ++s_.counts.vgps_agl;
    ++s_.agl_applied;
  } else {
    ++s_.counts.vgps_agl_rejected;
  }
  // A stated ground, once the learned one has settled: flagged when they disagree.
  if (ground && fix.ground_stated && s_.ground_learned && !s_.stated_checked &&
      s_.agl_applied >= o_.stated_check_fixes) {
    s_.stated_checked = true;
    const double d = fix.ground_m - s_.x[kGround];
    if (d * d / (s_.P(kGround, kGround) + fix.ground_var) > gate_[1]) {
      s_.ground_flagged = true;
      s_.ground_flag_m = d;
      ++s_.counts.stated_ground_flagged;
    }
  }
}

void FusionFilter::apply_fix(Source source, const PositionFix& fix) {
  const bool gnss = source == Source::kGnss;
  (gnss ? s_.counts.gnss : s_.counts.vgps)++;
  s_.last_fix[gnss ? 0 : 1] = std::make_pair(s_.t, fix);
  if (!s_.initialized) {
    initialize(fix);
    if (!gnss) s_.last_vgps = s_.t;
    return;
  }
  if (fix.has_height && !s_.height_known && std::isfinite(fix.enu.z()) && std::isfinite(fix.covariance(2, 2))) {
    // The first height: the vertical channel starts here (the horizontal is still gated below).
    s_.x[kP + 2] = fix.enu.z();
    s_.P.row(kP + 2).setZero();
    s_.P.col(kP + 2).setZero();
    s_.P(kP + 2, kP + 2) = fix.covariance(2, 2);
    s_.height_known = true;
  }
  const bool vgps_recent = s_.last_vgps && (s_.t - *s_.last_vgps) * 1e-9 <= o_.vgps_window_s;
  Eigen::Matrix3d R = fix.covariance;
  if (gnss) {
    const double floor2 = o_.gnss_min_sigma_m * o_.gnss_min_sigma_m;
    for (int i = 0; i < 3; ++i) R(i, i) = std::max(R(i, i), floor2);
  }
  bool pass;
  auto try_update = [&](bool apply) {
    if (fix.has_height && gnss) {
      const Eigen::Vector3d nu = fix.enu - s_.x.segment<3>(kP);
      Eigen::Matrix<double, 3, kN> H = Eigen::Matrix<double, 3, kN>::Zero();
      H.block<3, 3>(0, kP).setIdentity();
      return apply ? update<3>(nu, H, R) : mahalanobis2<3>(nu, H, R) <= gate_[3];
    }
    const Eigen::Vector2d nu = (fix.enu - s_.x.segment<3>(kP)).head<2>();
    Eigen::Matrix<double, 2, kN> H = Eigen::Matrix<double, 2, kN>::Zero();
    H.block<2, 2>(0, kP).setIdentity();
    const Eigen::Matrix2d R2 = R.topLeftCorner<2, 2>();
    return apply ? update<2>(nu, H, R2) : mahalanobis2<2>(nu, H, R2) <= gate_[2];
  };
  if (gnss && s_.gnss_flagged) {
    pass = try_update(false);
    s_.gnss_agree_run = pass ? s_.gnss_agree_run + 1 : 0;
    if (s_.gnss_agree_run < o_.clear_after) {
      if (!pass && reinitialize_if_locked_out(source, fix)) return;
      ++s_.counts.gnss_dropped_flagged;
      s_.last_rejection = "GNSS flagged: it disagreed with visual GPS (spoofed or jammed)";
      return;
    }
    s_.gnss_flagged = false;
    s_.gnss_reject_run = 0;
  }
  pass = try_update(true);
  if (pass) {
    s_.disagree_run = 0;
    if (gnss) {
      s_.gnss_reject_run = 0;
      if (o_.gnss_vertical_floor && fix.has_height && s_.P(kP + 2, kP + 2) < R(2, 2)) {
        // GNSS heights err together for minutes (the atmosphere, the geometry): their mean is no
        // better than one of them. The shortfall is added as an offset common to every height
        // the filter holds (the height, its clone, the ground learned from it), so that
        // relative heights keep what they know.
        Vec u = Vec::Zero();
        u[kP + 2] = u[kClone + 2] = 1;
        if (s_.ground_learned) u[kGround] = 1;
        s_.P += (R(2, 2) - s_.P(kP + 2, kP + 2)) * u * u.transpose();
      }
    } else {
      s_.last_vgps = s_.t;
      apply_vgps_height(fix);
      if (std::isfinite(fix.heading_rad) && std::isfinite(fix.heading_var)) {
        Eigen::Matrix<double, 1, kN> H = Eigen::Matrix<double, 1, kN>::Zero();
        H(0, kPsi) = 1;
        Eigen::Matrix<double, 1, 1> nu(wrap(fix.heading_rad - s_.x[kPsi])), Rh(fix.heading_var);
        update<1>(nu, H, Rh);
      }
    }
    return;
  }
  s_.last_rejection = std::string(gnss ? "GNSS" : "visual GPS") + " fix failed the gate";
  if (reinitialize_if_locked_out(source, fix)) return;
  if (!gnss) {
    ++s_.counts.vgps_rejected;
    return;
  }
  ++s_.counts.gnss_rejected;
  ++s_.gnss_reject_run;
  if (vgps_recent && s_.gnss_reject_run >= o_.flag_after) {
    s_.gnss_flagged = true;
    s_.gnss_agree_run = 0;
    ++s_.counts.gnss_flag_events;
    s_.last_rejection = "GNSS flagged: it disagrees with visual GPS (spoofed or jammed)";
  } else if (!vgps_recent && o_.reset_after > 0 && s_.gnss_reject_run >= o_.reset_after) {
    // Nothing vouches for the filter: trust GNSS again from here.
    s_.x.segment<3>(kP) = fix.enu;
    s_.P.block<3, kN>(kP, 0).setZero();
    s_.P.block<kN, 3>(0, kP).setZero();
    s_.P.block<3, 3>(kP, kP) = R;
    s_.clone_valid = false;
    s_.gnss_reject_run = 0;
    ++s_.counts.gnss_resets;
    s_.last_rejection = "GNSS rejected " + std::to_string(o_.reset_after) + " times in a row: position reset on GNSS";
  }
}

}  // namespace skyfix
