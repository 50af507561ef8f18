// The fusion filter: an extended Kalman filter over odometry (relative), visual GPS and GNSS
// (absolute), with Mahalanobis gates, a GNSS integrity check against visual GPS, and late
// measurements replayed inside a window. See docs/fusion.md for the derivation.
//
// State (12): p = ENU position (UTM easting, northing, height; m), v = velocity (m/s),
// psi = heading (ENU yaw, rad), b = heading bias of the odometry's attitude source (rad),
// c = a clone of p at the previous camera frame (stochastic cloning, for relative
// measurements), g = the ground's ellipsoidal height under the vehicle (m).
//   Process: constant velocity with white acceleration (accel_psd), heading and bias random
//   walks (heading_rate_psd, bias_psd), the ground a random walk per metre flown
//   (ground_psd: relief); the clone does not move.
//   Odometry d over (c -> p), rotated by the attitude heading:  d = R(b) (p - c) + n
//   The attitude heading the odometry used:                    psi_att = psi + b + n
//   Absolute fix (visual GPS horizontal; GNSS 3D):              z = p + n
//   Visual GPS heading:                                         z = psi + n
//   Visual GPS height above ground (from scale, or its 3D pose): z = p_up - g + n
//   The map's ground under a fix (a DEM, reference views):      z = g + n
// Every update is gated: d^2 = nu^T S^-1 nu against the chi-square quantile of `gate_probability`
// for its dimension; a rejected update is counted and not applied.
//
// GNSS integrity: when GNSS fixes fail the gate `flag_after` times in a row while visual GPS
// fixes have been accepted within `vgps_window_s`, GNSS is flagged (spoofed or jammed) and every
// fix is dropped until `clear_after` consecutive fixes pass the gate again. Without visual GPS,
// `reset_after` consecutive rejected GNSS fixes re-initialize the position on GNSS (0: never).
// `odometry_reset_after` consecutive rejected displacements re-initialize the velocity from the
// odometry: a manoeuvre the constant-velocity model did not expect must not lock odometry out.
// Lock-out recovery: when `reinit_after` fixes in a row fail the gate while GNSS and visual GPS
// agree with each other (within agree_window_s, both covariances), the filter is what went
// wrong (a bad initialization, a long coast): it re-initializes on the fixes and counts it.
// Heights (docs/fusion.md, "Heights and datums"): a visual GPS fix that states its height above
// ground updates p_up - g; the first one, while the height is known (GNSS), sets g = p_up - agl
// (the ground is learned while GNSS and the barometer are good, and carried through an
// outage). The map's ground (DEM, views) updates g, gated. A *stated* ground (a configured
// ground_alt_m) is not a measurement: it only starts g when nothing else can, and once g has
// been learned from stated_check_fixes heights it is checked against it: beyond the gate it is
// flagged (ground_flagged(), a warning) and never used. A fix with an altitude but no height
// above ground updates p_up on its own, gated in 1D. The first height of a filter started
// without one (on visual GPS) sets it, ungated.
//
// Late measurements (time before the filter's) within `late_window_s` roll the filter back to
// the last state before them and replay what followed; older ones are dropped and counted.
#pragma once

#include <Eigen/Core>

#include <deque>
#include <optional>
#include <string>
#include <variant>

#include "skyfix/core/base/time.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/params/params.h"

namespace skyfix {

struct FusionOptions {
  double accel_psd = 25;            // (m/s^2)^2/Hz: white acceleration (a multirotor manoeuvres; odometry is precise)
  double heading_rate_psd = 1;      // rad^2/s: heading random walk (turns are fast)
  double bias_psd = 1e-7;           // rad^2/s: heading-bias random walk
  double initial_bias_sigma_deg = 2;
  double initial_speed_sigma_mps = 10;
  double attitude_heading_sigma_deg = 0.05;  // white noise of the attitude heading
  double gate_probability = 0.9999;          // chi-square gate
  int flag_after = 3;
  int clear_after = 5;
  int reset_after = 25;
  int odometry_reset_after = 5;
  double vgps_window_s = 10;
  double late_window_s = 2;
  double gnss_min_sigma_m = 0.5;  // floor under a fix's stated accuracy
  double agree_window_s = 2;      // a GNSS and a visual GPS fix this close in time may vouch for each other
  int reinit_after = 3;           // consecutive rejected fixes that agree with the other source: re-initialize
  double ground_psd = 1;          // m^2 per metre flown: the ground's random walk under the vehicle
  bool gnss_vertical_floor = true;  // the height's variance never below one GNSS fix's
  int stated_check_fixes = 5;     // heights above ground learned before a stated ground is checked
  template <class O>
  static void declare_fields(Schema<O>& s);
  static void declare(Schema<FusionOptions>& s) { declare_fields(s); }
};

// An absolute position fix in the filter's UTM zone.
struct PositionFix {
  Eigen::Vector3d enu = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
  bool has_height = true;  // GNSS: a 3D fix; visual GPS: an altitude from scale (enu.z, covariance(2, 2))
  double heading_rad = NAN, heading_var = NAN;  // ENU yaw (visual GPS), when known
  // Visual GPS: the height above ground and its variance; the ground under the fix, its
  // variance and whether it was only stated (a configured height) rather than measured (a
  // DEM, reference views). NaN when not known.
  double agl_m = NAN, agl_var = NAN;
  double ground_m = NAN, ground_var = NAN;
  bool ground_stated = false;
};

struct FusionCounts {
  int odometry = 0, odometry_rejected = 0, odometry_invalid = 0, odometry_resets = 0;
  int gnss = 0, gnss_rejected = 0, gnss_dropped_flagged = 0, gnss_flag_events = 0, gnss_resets = 0;
  int vgps = 0, vgps_rejected = 0;
  int late_replayed = 0, late_dropped = 0;
  int vgps_height = 0, vgps_height_rejected = 0;
  int vgps_agl = 0, vgps_agl_rejected = 0;  // heights above ground applied / failing the gate
  int ground = 0, ground_rejected = 0;      // the map's ground applied / failing the gate
  int stated_ground_flagged = 0;            // stated grounds that contradicted the learned one
  int reinitializations = 0;
};

class FusionFilter {
 public:
  static constexpr int kN = 12;
  using Vec = Eigen::Matrix<double, kN, 1>;
  using Mat = Eigen::Matrix<double, kN, kN>;
  enum class Source { kGnss, kVgps };

  explicit FusionFilter(const FusionOptions& o);

  void add_odometry(Timestamp t, const msg::Displacement& d);
  void add_fix(Timestamp t, Source source, const PositionFix& fix);

  bool initialized() const { return s_.initialized; }
  Timestamp time() const { return s_.t; }
  Eigen::Vector3d position() const { return s_.x.head<3>(); }
  Eigen::Vector3d velocity() const { return s_.x.segment<3>(3); }
  double heading_rad() const { return s_.x[6]; }
  double heading_bias_rad() const { return s_.x[7]; }
  Eigen::Matrix3d position_covariance() const { return s_.P.topLeftCorner<3, 3>(); }
  double heading_variance() const { return s_.P(6, 6); }
  // The ground under the vehicle (ellipsoidal) and its variance, once learned or measured.
  bool ground_known() const { return s_.ground_known; }
  double ground_height() const { return s_.x[11]; }
  double ground_variance() const { return s_.P(11, 11); }
  // A stated ground contradicted GNSS and the barometer (by ground_flag_m metres): it is not used.
  bool ground_flagged() const { return s_.ground_flagged; }
  double ground_flag_m() const { return s_.ground_flag_m; }
  bool gnss_flagged() const { return s_.gnss_flagged; }
  const FusionCounts& counts() const { return s_.counts; }
  // Why the last measurement was not applied ("" when it was).
  const std::string& last_rejection() const { return s_.last_rejection; }

  // Chi-square quantile for `dof` degrees of freedom (Wilson–Hilferty).
  static double chi2_quantile(double probability, int dof);

 private:
  struct Odometry {
    msg::Displacement d;
  };
  struct Fix {
    Source source;
    PositionFix fix;
  };
  using Measurement = std::variant<Odometry, Fix>;
  struct State {
    bool initialized = false, clone_valid = false;
    bool height_known = false;  // a height (GNSS 3D, visual GPS altitude) was ever applied
    bool ground_known = false;  // g was started (learned, measured or stated)
    bool ground_learned = false;  // g was started from the height (not from a stated ground)
    int agl_applied = 0;          // heights above ground applied since g was learned
    bool ground_flagged = false, stated_checked = false;
    double ground_flag_m = 0;
    Timestamp t = 0;
    Vec x = Vec::Zero();
    Mat P = Mat::Identity();
    bool gnss_flagged = false;
    int gnss_reject_run = 0, gnss_agree_run = 0, odometry_reject_run = 0;
    std::optional<Timestamp> last_vgps;
    std::optional<double> attitude_heading;  // the last attitude heading seen (for initialization)
    // The last fix of each source (gated or not), and how many rejected fixes in a row agreed
    // with the other source: the filter, not the sensors, is then what is wrong.
    std::optional<std::pair<Timestamp, PositionFix>> last_fix[2];
    int disagree_run = 0;
    FusionCounts counts;
    std::string last_rejection;
  };
  struct Entry {
    Timestamp t;
    Measurement m;
    State before;
  };

  void add(Timestamp t, Measurement m);
  void apply(Timestamp t, const Measurement& m);
  void predict(Timestamp t);
  void apply_odometry(const msg::Displacement& d);
  void apply_fix(Source source, const PositionFix& fix);
  // A visual GPS fix's height: above ground (with the map's ground) or an altitude alone.
  void apply_vgps_height(const PositionFix& fix);
  void initialize(const PositionFix& fix);
  // True when the newest fix of the other source, within agree_window_s, agrees with `fix`.
  bool sources_agree(Source source, const PositionFix& fix) const;
  // After reinit_after rejected fixes that the other source confirms: start again from them.
  bool reinitialize_if_locked_out(Source source, const PositionFix& fix);
  // Gated EKF update; returns false (and changes nothing) when the gate rejects it.
  template <int M>
  bool update(const Eigen::Matrix<double, M, 1>& nu, const Eigen::Matrix<double, M, kN>& H,
              const Eigen::Matrix<double, M, M>& R);
  template <int M>
  double mahalanobis2(const Eigen::Matrix<double, M, 1>& nu, const Eigen::Matrix<double, M, kN>& H,
                      const Eigen::Matrix<double, M, M>& R) const;

  FusionOptions o_;
  double gate_[4];
  State s_;
  std::deque<Entry> history_;
};

template <class O>
void FusionOptions::declare_fields(Schema<O>& s) {
  using T = FusionOptions;
  s.template param<double>("accel_psd", &T::accel_psd)
      .range(1e-6, 1e4)
      .unit("(m/s^2)^2/Hz")
      .doc("white acceleration of the constant-velocity model (how fast the vehicle can change velocity)");
  s.template param<double>("heading_rate_psd", &T::heading_rate_psd).range(0, 100).unit("rad^2/s").doc("heading random walk");
  s.template param<double>("bias_psd", &T::bias_psd)
      .range(0, 1)
      .unit("rad^2/s")
      .doc("random walk of the attitude source's heading bias");
  s.template param<double>("initial_bias_sigma_deg", &T::initial_bias_sigma_deg)
      .range(0, 180)
      .unit("deg")
      .doc("initial 1-sigma of the attitude heading bias");
  s.template param<double>("initial_speed_sigma_mps", &T::initial_speed_sigma_mps)
      .range(0.01, 1000)
      .unit("m/s")
      .doc("initial 1-sigma of each velocity axis");
  s.template param<double>("attitude_heading_sigma_deg", &T::attitude_heading_sigma_deg)
      .range(0.001, 180)
      .unit("deg")
      .doc("white noise of the attitude heading carried by odometry");
  s.template param<double>("gate_probability", &T::gate_probability)
      .range(0.5, 0.999999)
      .doc("Mahalanobis gate: a measurement is rejected beyond this chi-square quantile");
  s.template param<int>("flag_after", &T::flag_after)
      .range(1, 1000)
      .doc("consecutive GNSS fixes failing the gate, with visual GPS accepted, that flag GNSS as spoofed/jammed");
  s.template param<int>("clear_after", &T::clear_after)
      .range(1, 1000)
      .doc("consecutive GNSS fixes passing the gate that clear the flag");
  s.template param<int>("reset_after", &T::reset_after)
      .range(0, 100000)
      .doc("without visual GPS: consecutive rejected GNSS fixes that re-initialize the position on GNSS (0: never)");
  s.template param<int>("odometry_reset_after", &T::odometry_reset_after)
      .range(1, 100000)
      .doc("consecutive odometry displacements failing the gate that re-initialize the velocity from odometry "
           "(the motion model was wrong, e.g. a sharp manoeuvre)");
  s.template param<double>("vgps_window_s", &T::vgps_window_s)
      .range(0, 1e5)
      .unit("s")
      .doc("visual GPS accepted within this time vouches for the filter against GNSS");
  s.template param<double>("late_window_s", &T::late_window_s)
      .range(0, 600)
      .unit("s")
      .doc("late measurements up to this age are applied by rolling back and replaying; older ones are dropped");
  s.template param<double>("agree_window_s", &T::agree_window_s)
      .range(0, 60)
      .unit("s")
      .doc("a GNSS and a visual GPS fix at most this far apart in time can confirm each other (lock-out recovery)");
  s.template param<int>("reinit_after", &T::reinit_after)
      .range(0, 1000)
      .doc("consecutive fixes the filter rejects while GNSS and visual GPS agree with each other: re-initialize on "
           "them and say so (0: never)");
  s.template param<double>("ground_psd", &T::ground_psd)
      .range(0, 1e4)
      .unit("m^2/m")
      .doc("random walk of the ground's height under the vehicle, per metre flown (relief: about slope^2 x the "
           "distance over which the slope holds; 1 = 10 m over 100 m)");
  s.template param<bool>("gnss_vertical_floor", &T::gnss_vertical_floor)
      .doc("keep the height's variance at least one GNSS fix's vertical variance while GNSS updates it: GNSS "
           "height errors are correlated for minutes, so their mean is no better than one fix (false: fixes "
           "taken as independent, the filter then claims more than it knows)");
  s.template param<int>("stated_check_fixes", &T::stated_check_fixes)
      .range(1, 10000)
      .doc("heights above ground learned (with GNSS or the barometer) before a stated ground (a configured "
           "ground_alt_m) is checked against the learned one and flagged when it disagrees");
  s.template param<double>("gnss_min_sigma_m", &T::gnss_min_sigma_m)
      .range(0, 100)
      .unit("m")
      .doc("floor under a GNSS fix's stated 1-sigma accuracy");
}

}  // namespace skyfix
