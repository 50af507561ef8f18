// Inertial-aided homography odometry for a downward camera over flat ground: metric
// displacement between two frames from tracked points, the attitude of each frame (IMU/AHRS)
// and the height above ground (barometer), summed from an anchor (the last good GNSS fix).
//
// Per frame pair (the paper's eqs. 5 and 9-12, in this form):
//   1. De-rotation. Each pixel p becomes a world ray r = R_wc unproject(p) (R_wc = attitude x
//      camera mount) and a level, north-aligned image point u = (r_e, r_n) / (-r_u). Rays more
//      than max_ray_angle_deg from the vertical are dropped (an error of one pixel there moves
//      u by 1/cos^2 of the angle: 2x at 45 deg, 33x at 80 deg on a fisheye's rim). In these
//      coordinates the ground plane at height h maps between frames by a pure similarity:
//        u_cur = (h_prev / h_cur) u_prev - d / h_cur,     d = camera displacement (E, N)
//   2. RANSAC homography between u_prev and u_cur (threshold ransac_px / focal) rejects the
//      points off that model: moving objects, bad tracks.
//   3. Metric displacement from the inliers: every ground point G satisfies
//      G = C_prev + h_prev u_prev = C_cur + h_cur u_cur, so d_i = h_prev u_prev,i - h_cur u_cur,i
//      and d = mean(d_i) (least squares); up = h_cur - h_prev. The similarity's scale is also
//      reported (scale_ratio = h_prev / h_cur seen by the images), a check on the barometer.
//   4. Covariance: the spread of d_i over sqrt(n), the height noise through the mean level
//      point (d moves by -u_cur dh: large in a banked turn, where the camera looks sideways),
//      and the attitude noise h sigma_att (differenced between frames).
// Height: raw barometer noise (0.3 m) would put ~0.1 m of noise per frame into d when banked;
// HeightFilter blends the barometer with the images' scale ratio (h_cur = h_prev / s, precise
// to ~1e-4 per frame) in a complementary filter of time constant height_smoothing_s.
// Summing (eq. 13): C_k = C_anchor + sum d, with covariance sum Sigma_k plus the heading
// error's growth sigma_psi^2 (perp r)(perp r)^T, r = C_k - C_anchor.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/params/params.h"
#include "skyfix/sensors/camera/camera_model.h"

namespace skyfix {

struct HomographyOdometryOptions {
  double ransac_px = 2.0;           // RANSAC threshold, image pixels
  int min_inliers = 15;             // fewer: the frame pair is not trusted
  double min_height_m = 2;          // below: the ground-plane model is not used
  double height_sigma_m = 0.3;      // barometer noise, 1-sigma (covariance)
  double attitude_sigma_deg = 0.02; // change of the tilt error between frames, 1-sigma (covariance)
  double heading_sigma_deg = 0.3;   // heading error of the attitude source, 1-sigma (covariance growth)
  double height_smoothing_s = 2.0;  // complementary filter of barometer and image scale (0: raw barometer)
  double max_ray_angle_deg = 45;    // tracks seen farther from the vertical are not used
  double yaw_check_deg = 60;        // the images' rotation against the attitude's yaw change (0: off)
  bool yaw_correct = true;          // a contradiction corrects the yaw (else: the pair is not used)
  template <class O>
  static void declare_fields(Schema<O>& s);
  static void declare(Schema<HomographyOdometryOptions>& s) { declare_fields(s); }
};

// The camera's state at one frame: world ENU <- camera rotation and height above the ground.
struct FrameGeometry {
  Eigen::Quaterniond q_world_camera = Eigen::Quaterniond::Identity();
  double height_m = 0;  // above the ground
  double ground_m = 0;  // the ground's height (relative or ellipsoidal): a displacement's up = change of both
};

// Compass heading of image up for a camera with this world ENU <- camera rotation.
double camera_heading_deg(const Eigen::Quaterniond& q_world_camera);

// Steps 1-2: the RANSAC inliers in level coordinates and the images' scale ratio.
struct LevelMatches {
  std::vector<Eigen::Vector2d> previous, current;  // level, north-aligned image points (inliers)
  int matches = 0;
  int beyond_cone = 0;       // matches dropped for a ray past max_ray_angle_deg (in either frame)
  double scale_ratio = NAN;  // h_prev / h_cur seen by the images
  // The rotation left between the level point sets (counter-clockwise, degrees): what the
  // images say the camera turned about the vertical beyond the attitude's yaw change. About 0
  // when the attitude is right; see YawCheck.
  double rotation_deg = NAN;
  double heading_deg = NAN;  // compass heading of image up at the current frame
  std::string reason;        // why too few; empty when usable
};
LevelMatches level_matches(const std::vector<cv::Point2f>& previous, const std::vector<cv::Point2f>& current,
                           const CameraModel& camera, const Eigen::Quaterniond& q_world_camera_before,
                           const Eigen::Quaterniond& q_world_camera_after, const HomographyOdometryOptions& o);
// Steps 3-4 at the given heights above ground; `height_sigma_m`: the heights' 1-sigma.
msg::Displacement metric_displacement(const LevelMatches& m, double height_before, double height_after,
                                      double height_sigma_m, const HomographyOdometryOptions& o);

// All four steps with the raw heights of `before` and `after`.
msg::Displacement homography_displacement(const std::vector<cv::Point2f>& previous,
                                          const std::vector<cv::Point2f>& current, const CameraModel& camera,
                                          const FrameGeometry& before, const FrameGeometry& after,
                                          const HomographyOdometryOptions& o);

// The attitude's yaw against the images. A frame pair whose level points are still rotated by
// more than yaw_check_deg contradicts the attitude's yaw change: a compass or gimbal yaw that
// jumps while the camera did not turn (brighton-beach's middle line: the XMP yaw turns 177 deg,
// the images do not), or a turn the attitude missed. With yaw_correct the images win: the
// camera's yaw is offset by the disagreement from that pair on (the offset returns to 0 when
// the attitude turns back); without it the pair is not used. The check is for gross errors (a
// flipped or frozen yaw, a 90 deg mount): below the threshold the attitude is kept. Measured on
// seneca (fixed wing, XMP attitude per photo), images and attitude disagree by up to 44 deg
// pair to pair, noise that does not persist: integrating the images' rotation there (the
// correction at 10 deg) made the directions worse (p90 error 26 -> 35 deg).
class YawCheck {
 public:
  explicit YawCheck(const HomographyOdometryOptions& o) : check_deg_(o.yaw_check_deg), correct_(o.yaw_correct) {}
  // The camera's attitude with the current yaw offset.
  Eigen::Quaterniond corrected(const Eigen::Quaterniond& q_world_camera) const;
  // The pair's level matches (made with corrected() attitudes) checked: true when they
  // contradict the attitude; with yaw_correct the offset then takes the disagreement.
  bool contradicts(const LevelMatches& m);
  double offset_deg() const { return offset_deg_; }
  int contradictions() const { return contradictions_; }
  bool correcting() const { return correct_; }

 private:
  double check_deg_;
  bool correct_;
  double offset_deg_ = 0;
  int contradictions_ = 0;
};

// Height above ground per frame: the barometer blended with the images' scale ratio.
class HeightFilter {
 public:
  HeightFilter(double time_constant_s, double baro_sigma_m) : tau_(time_constant_s), sigma_(baro_sigma_m) {}
  // `scale_ratio`: h_prev / h_cur from the images (NaN: unknown, the barometer alone).
  double update(double baro_height_m, double scale_ratio, double dt_s);
  double sigma_m() const { return sigma_eff_; }  // 1-sigma of the filtered height
  void reset() { have_ = false; }

 private:
  double tau_, sigma_;
  bool have_ = false;
  double h_ = 0, sigma_eff_ = 0;
};

// Where an aircraft that flies where it points went between two frames of compass headings
// h0 and h1 turning at a constant rate: the mean of the two headings' unit vectors (ENU). Its
// norm, cos of half the turn, shortens the chord of the arc (exact: sinc; within 10 % up to a
// 90 deg turn); a U-turn gives about 0, no direction.
Eigen::Vector2d coast_direction(double heading_before_deg, double heading_after_deg);

// The ground speed flown on each course, learned from the valid steps: a fixed wing in wind
// flies upwind slowly and downwind fast (seneca: 6 against 12 m/s), so the last speed is the
// wrong one for a turn onto the other leg. speed(course) is the mean of the speeds seen on
// courses near it (Gaussian weights over the course difference, `kernel_deg` wide), NaN when
// no course within 3 kernels has been flown.
class CourseSpeeds {
 public:
  explicit CourseSpeeds(double kernel_deg = 20, std::size_t keep = 200) : kernel_deg_(kernel_deg), keep_(keep) {}
  void add(double course_deg, double speed_mps);
  double speed(double course_deg) const;

 private:
  double kernel_deg_;
  std::size_t keep_;
  std::vector<std::pair<double, double>> seen_;  // (course deg, speed m/s), the last `keep_`
};

// The compass headings of the two frames of a failed pair, for a fixed wing's coast.
struct CoastHeadings {
  double before_deg, after_deg;
};

// Eq. 13: displacements summed from an anchor, with the covariance described above.
class DeadReckoning {
 public:
  explicit DeadReckoning(double heading_sigma_deg = 0.3) : heading_sigma_rad_(heading_sigma_deg * M_PI / 180) {}
  void anchor(const Eigen::Vector3d& position, const Eigen::Matrix3d& covariance);
  // Adds a valid displacement; an invalid one coasts for `dt_s`, with its variance grown by
  // (coast_sigma_mps dt)^2 per axis: at the last velocity or, given the frames' headings (a
  // fixed wing), at the mean of the two headings' velocities, each at the speed flown on that
  // course before (CourseSpeeds; the last horizontal speed where none was), so that a turn
  // shortens the step as coast_direction() does and a turn onto the other leg takes its speed.
  void add(const msg::Displacement& d, double coast_sigma_mps = 2.0, const std::optional<CoastHeadings>& headings = {});
  bool anchored() const { return anchored_; }
  const Eigen::Vector3d& position() const { return position_; }
  Eigen::Matrix3d covariance() const;
  double distance_m() const { return distance_m_; }  // travelled since the anchor
  int coasted() const { return coasted_; }

 private:
  double heading_sigma_rad_;
  bool anchored_ = false;
  Eigen::Vector3d anchor_ = Eigen::Vector3d::Zero(), position_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_ = Eigen::Matrix3d::Zero();
  double distance_m_ = 0;
  int coasted_ = 0;
  CourseSpeeds courses_;
};

template <class O>
void HomographyOdometryOptions::declare_fields(Schema<O>& s) {
  using T = HomographyOdometryOptions;
  s.template param<double>("ransac_px", &T::ransac_px).range(0.1, 50).unit("px").doc("RANSAC homography threshold");
  s.template param<int>("min_inliers", &T::min_inliers).range(4, 100000).doc("fewer inliers: the frame pair is not used");
  s.template param<double>("min_height_m", &T::min_height_m)
      .range(0, 1e4)
      .unit("m")
      .doc("below this height above ground the ground-plane model is not used");
  s.template param<double>("height_sigma_m", &T::height_sigma_m)
      .range(0, 100)
      .unit("m")
      .doc("barometer noise, 1-sigma (enters the covariance)");
  s.template param<double>("attitude_sigma_deg", &T::attitude_sigma_deg)
      .range(0, 10)
      .unit("deg")
      .doc("change of the attitude's tilt error between two frames, 1-sigma (enters the covariance)");
  s.template param<double>("heading_sigma_deg", &T::heading_sigma_deg)
      .range(0, 180)
      .unit("deg")
      .doc("heading error of the attitude source, 1-sigma: the summed position's covariance grows with it");
  s.template param<double>("height_smoothing_s", &T::height_smoothing_s)
      .range(0, 600)
      .unit("s")
      .doc("time constant blending the barometer with the images' scale ratio (0: raw barometer per frame)");
  s.template param<double>("max_ray_angle_deg", &T::max_ray_angle_deg)
      .range(0, 90)
      .unit("deg")
      .doc("tracked points whose ray is farther than this from the vertical are not used: their level coordinates "
           "carry 1/cos^2 of the pixel error and the flat-ground error grows with distance (a fisheye's edge; a "
           "640x480 pinhole at f = 500 reaches 39 deg); 0: every point above the horizon");
  s.template param<double>("yaw_check_deg", &T::yaw_check_deg)
      .range(0, 180)
      .unit("deg")
      .doc("a frame pair whose images turned this much more (or less) than the attitude's yaw contradicts the "
           "attitude (a flipped or frozen yaw): warned and counted (0: no check)");
  s.template param<bool>("yaw_correct", &T::yaw_correct)
      .doc("on a yaw contradiction the images win: the camera's yaw is offset by the disagreement from that pair "
           "on (false: the pair is not used, the position coasts)");
}

}  // namespace skyfix
