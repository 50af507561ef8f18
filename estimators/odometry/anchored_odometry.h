// The homography odometry as a running estimator: one call per frame turns the tracks between
// the previous frame and this one, the attitude and the barometric height into a displacement
// and a summed pose, anchored at GNSS fixes (homography_odometry.h has the per-pair math).
//
//   AnchoredOdometry odo(options, "odometry");          // the name prefixes its log lines
//   odo.add_fix(t, fix);                                // GNSS: anchors at the next frame >= t
//   AnchoredOdometry::Step s = odo.frame(t, previous_pts, current_pts, camera, q_world_camera, baro_alt_m);
//   if (s.delta) ...;  publish(s.pose);                 // no delta on the first frame
//
// The height above ground is the barometer less ground_height_m, or, with a `dem`, the
// barometer brought to the ellipsoid at the last GNSS anchor less the DEM's height under the
// summed position (relief is then not mistaken for a change of scale).
//
// Per frame (method "homography"): the pair is de-rotated and matched on the level plane; a
// pair that turned otherwise than the attitude's yaw is corrected or refused (YawCheck); the
// height is the barometer blended with the images' scale (HeightFilter); the displacement is
// summed, or the position coasts (DeadReckoning: at the last velocity, or along the camera's
// heading for a fixed wing). A pending GNSS fix then re-anchors the sum, carried forward from
// its own time at the odometry's velocity. Method "naive" is the naive OpenCV script's step
// (naive_odometry.h), a failed pair reusing the last step: the reference to compare with.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

#include "skyfix/core/base/time.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/core/params/params.h"
#include "skyfix/estimators/odometry/homography_odometry.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/map/dem.h"

namespace skyfix {

struct AnchoredOdometryOptions : HomographyOdometryOptions {
  double ground_height_m = 0;    // the ground above the barometer's zero
  std::filesystem::path dem;     // the ground's heights: height above ground from the DEM
  std::string dem_datum = "auto";
  double dem_geoid_height_m = std::numeric_limits<double>::quiet_NaN();
  double dem_sigma_m = 5;
  bool reanchor = true;          // at every good fix (false: the first only)
  double max_gnss_sigma_m = 5;   // a fix is good for anchoring at this horizontal 1-sigma or better
  int utm_zone = 0;              // of the output (0: the first fix's)
  double coast_sigma_mps = 2;    // growth of a coasting position's 1-sigma
  std::string method = "homography";  // or "naive"
  std::string coast = "velocity";     // or "heading" (a fixed wing)
  template <class O>
  static void declare_fields(Schema<O>& s);
  static void declare(Schema<AnchoredOdometryOptions>& s) { declare_fields(s); }
};

class AnchoredOdometry {
 public:
  AnchoredOdometry(const AnchoredOdometryOptions& o, std::string name);

  // A GNSS fix: kept for the next frame at or after `t` when it is good enough (and, without
  // reanchor, when no anchor was taken yet). Returns whether it was kept.
  bool add_fix(Timestamp t, const msg::GnssFix& fix);

  struct Step {
    std::optional<msg::Displacement> delta;  // none on the first frame
    msg::PoseEstimate pose;                  // source left empty: the caller names itself
  };
  // One frame: `previous[i]` in the last frame is `current[i]` in this one (pixels of `camera`);
  // `q_world_camera` the attitude times the camera mount; `baro_alt_m` the barometric height.
  Step frame(Timestamp t, const std::vector<cv::Point2f>& previous, const std::vector<cv::Point2f>& current,
             const CameraModel& camera, const Eigen::Quaterniond& q_world_camera, double baro_alt_m);

  // The run's summary in the log: failed pairs, distance since the anchor, yaw contradictions.
  void log_summary() const;
  int failed() const { return failed_; }

 private:
  struct Prev {
    Timestamp t;
    FrameGeometry g;
  };
  struct PendingFix {
    Timestamp t;
    msg::GnssFix fix;
  };
  msg::Displacement homography(Timestamp t, const Eigen::Quaterniond& q_attitude, const std::vector<cv::Point2f>& a,
                               const std::vector<cv::Point2f>& b, const CameraModel& cam, FrameGeometry& g, double dt);
  msg::Displacement naive(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b, const CameraModel& cam,
                          const FrameGeometry& g, double dt);
  void check_yaw(Timestamp t, const Eigen::Quaterniond& q_attitude, const std::vector<cv::Point2f>& a,
                 const std::vector<cv::Point2f>& b, const CameraModel& cam, FrameGeometry& g, LevelMatches& lm);
  void warn_if_tracks_wasted(const LevelMatches& lm, const CameraModel& cam);
  void anchor(Timestamp t);
  msg::PoseEstimate pose(const msg::Displacement& d, const FrameGeometry& g) const;

  AnchoredOdometryOptions o_;
  std::string name_;
  DeadReckoning dr_;
  HeightFilter height_;
  YawCheck yaw_;
  std::optional<Prev> prev_;
  std::optional<PendingFix> pending_;
  std::optional<msg::Displacement> last_valid_;
  long tracks_seen_ = 0, tracks_beyond_ = 0;
  int pairs_seen_ = 0;
  bool cone_warned_ = false;
  int zone_ = 0;
  bool north_ = true;
  int failed_ = 0;
  // Over a DEM: the barometer's zero on the ellipsoid (learned at each GNSS anchor), so that the
  // height above the ground is baro + offset - DEM(under the summed position).
  std::shared_ptr<const Dem> dem_;
  std::optional<double> baro_offset_m_;
  double last_baro_m_ = NAN;
  double ground_m_ = 0;  // the ground of the last frame, on the barometer's scale
  bool dem_started_ = false;
  int off_dem_ = 0;  // frames whose position the DEM did not cover (baro - ground_height_m used)
  double height_above_ground(double baro_alt_m);
};

template <class O>
void AnchoredOdometryOptions::declare_fields(Schema<O>& s) {
  using T = AnchoredOdometryOptions;
  HomographyOdometryOptions::declare_fields(s);
  s.template param<double>("ground_height_m", &T::ground_height_m)
      .range(-1e4, 1e4)
      .unit("m")
      .doc("height of the ground above the barometer's zero (take-off point): height above ground = baro - this "
           "(without a dem, or before the first GNSS anchor)");
  declare_dem_fields(s);
  s.template param<bool>("reanchor", &T::reanchor)
      .doc("re-anchor at every good GNSS fix (false: only at the first one, pure odometry after it)");
  s.template param<double>("max_gnss_sigma_m", &T::max_gnss_sigma_m)
      .range(0, 1e4)
      .unit("m")
      .doc("a GNSS fix is good for anchoring when its horizontal 1-sigma is at most this (0 unknown: good)");
  s.template param<int>("utm_zone", &T::utm_zone).range(0, 60).doc("UTM zone of the output (0: the first fix's)");
  s.template param<double>("coast_sigma_mps", &T::coast_sigma_mps)
      .range(0, 1000)
      .unit("m/s")
      .doc("when a frame pair fails, the position coasts (see coast); its 1-sigma grows this fast");
  s.template param<std::string>("method", &T::method)
      .choices({"homography", "naive"})
      .doc("homography: de-rotated ground-plane odometry (see the description); naive: the naive OpenCV script, "
           "the reference to compare with on the same matches (raw-pixel homography, the principal point's "
           "motion x height / f turned by the heading, roll and pitch ignored, a failed pair reuses the last "
           "step; estimators/odometry/naive_odometry.h). The yaw check and coast apply to homography only");
  s.template param<std::string>("coast", &T::coast)
      .choices({"velocity", "heading"})
      .doc("how a failed frame pair coasts: at the last velocity (a multirotor), or along the camera's heading "
           "(a fixed wing, which flies where it points): the mean of the two frames' heading velocities, each at "
           "the ground speed flown on that course before (wind makes the legs' speeds differ; the last speed "
           "where that course was not flown), so a turn between the frames shortens the step");
}

}  // namespace skyfix
