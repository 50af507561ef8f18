#include "skyfix/estimators/odometry/anchored_odometry.h"

#include <algorithm>
#include <cmath>

#include "skyfix/core/base/log.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/estimators/odometry/naive_odometry.h"

namespace skyfix {

AnchoredOdometry::AnchoredOdometry(const AnchoredOdometryOptions& o, std::string name)
    : o_(o), name_(std::move(name)), dr_(o.heading_sigma_deg), height_(o.height_smoothing_s, o.height_sigma_m),
      yaw_(o) {
  if (!o_.dem.empty()) dem_ = std::make_shared<const Dem>(Dem::load(dem_spec_of(o_)));
}

double AnchoredOdometry::height_above_ground(double baro) {
  last_baro_m_ = baro;
  ground_m_ = 0;
  if (!dem_ || !baro_offset_m_ || !dr_.anchored()) return baro - o_.ground_height_m;
  const Eigen::Vector3d x = dr_.position();
  const auto h = dem_->height(geo::from_utm({x.x(), x.y(), zone_, north_}));
  if (!h) {
    if (off_dem_++ == 0)
      SKYFIX_LOG_WARN("{}: the DEM does not cover the position ({:.0f} E, {:.0f} N): the barometer less "
                      "ground_height_m is the height above ground there",
                      name_, x.x(), x.y());
    return baro - o_.ground_height_m;
  }
  ground_m_ = *h - *baro_offset_m_ - o_.ground_height_m;  // on the barometer's scale: height + ground = baro - ground_height_m
  const double agl = baro + *baro_offset_m_ - *h;
  if (!dem_started_ && prev_) {
    // The first frame over the DEM: the previous frame is seen over this one's ground, so
    // that neither its altitude (height + ground) nor the ground steps between the two.
    dem_started_ = true;
    prev_->g.height_m -= ground_m_ - prev_->g.ground_m;
    prev_->g.ground_m = ground_m_;
  }
  return agl;
}

bool AnchoredOdometry::add_fix(Timestamp t, const msg::GnssFix& g) {
  if (o_.max_gnss_sigma_m > 0 && g.h_std_m > o_.max_gnss_sigma_m) return false;
  if (!o_.reanchor && (dr_.anchored() || pending_)) return false;
  pending_ = PendingFix{t, g};
  return true;
}

AnchoredOdometry::Step AnchoredOdometry::frame(Timestamp t, const std::vector<cv::Point2f>& a,
                                               const std::vector<cv::Point2f>& b, const CameraModel& cam,
                                               const Eigen::Quaterniond& q_attitude, double baro_alt_m) {
  FrameGeometry g{yaw_.corrected(q_attitude), height_above_ground(baro_alt_m)};
  g.ground_m = ground_m_;
  Step s;
  msg::Displacement d;
  if (!prev_) {
    g.height_m = height_.update(g.height_m, NAN, 0);
  } else {
    const double dt = (t - prev_->t) * 1e-9;
    d = o_.method == "naive" ? naive(a, b, cam, g, dt) : homography(t, q_attitude, a, b, cam, g, dt);
    s.delta = d;
  }
  prev_ = Prev{t, g};
  if (pending_ && pending_->t <= t) anchor(t);
  s.pose = pose(d, g);
  return s;
}

void AnchoredOdometry::log_summary() const {
  SKYFIX_LOG_INFO("{}: {} frame pairs failed and {}; {:.0f} m since the last anchor", name_, failed_,
                  o_.method == "naive" ? "reused the last step" : "coasted", dr_.distance_m());
  if (yaw_.contradictions())
    SKYFIX_LOG_WARN("{}: {} frame pairs contradicted the attitude's yaw ({}); yaw offset at the end {:.1f} deg", name_,
                    yaw_.contradictions(), yaw_.correcting() ? "corrected from the images" : "not used",
                    yaw_.offset_deg());
}

// method = "homography": the pair's displacement (yaw checked, height filtered, `g` updated),
// summed, or coasted when the pair fails.
msg::Displacement AnchoredOdometry::homography(Timestamp t, const Eigen::Quaterniond& q_attitude,
                                               const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b,
                                               const CameraModel& cam, FrameGeometry& g, double dt) {
  LevelMatches lm = level_matches(a, b, cam, prev_->g.q_world_camera, g.q_world_camera, o_);
  warn_if_tracks_wasted(lm, cam);
  if (yaw_.contradicts(lm)) check_yaw(t, q_attitude, a, b, cam, g, lm);
  if (dem_started_)  // over a DEM the barometer's altitude is filtered (the images' scale follows the relief)
    g.height_m = height_.update(g.height_m + g.ground_m, NAN, dt) - g.ground_m;
  else
    g.height_m = height_.update(g.height_m, lm.reason.empty() ? lm.scale_ratio : NAN, dt);
  msg::Displacement d = metric_displacement(lm, prev_->g.height_m, g.height_m, height_.sigma_m(), o_);
  d.delta_enu.z() += g.ground_m - prev_->g.ground_m;  // over relief, the vehicle's climb is not the change of height above ground
  d.dt_s = dt;
  if (!d.valid) ++failed_;
  std::optional<CoastHeadings> headings;
  if (o_.coast == "heading")
    headings = CoastHeadings{camera_heading_deg(prev_->g.q_world_camera), camera_heading_deg(g.q_world_camera)};
  dr_.add(d, o_.coast_sigma_mps, headings);
  if (d.valid) last_valid_ = d;
  return d;
}

// Most tracks past max_ray_angle_deg: said once, after 20 pairs, with the likely cause. A
// camera that sees past the cone (a fisheye) wants its tracker to keep inside it; one that
// does not looks too far from the vertical (an oblique mount, or the first pairs banked).
void AnchoredOdometry::warn_if_tracks_wasted(const LevelMatches& lm, const CameraModel& cam) {
  if (cone_warned_) return;
  tracks_seen_ += lm.matches;
  tracks_beyond_ += lm.beyond_cone;
  if (++pairs_seen_ < 20) return;
  cone_warned_ = true;
  if (!(tracks_beyond_ > 0.3 * tracks_seen_)) return;
  const double cut = o_.max_ray_angle_deg;
  bool sees_past = false;
  for (double x : {0.0, cam.width() - 1.0})
    for (double y : {0.0, cam.height() - 1.0})
      sees_past = sees_past || std::acos(std::clamp(cam.unproject({x, y}).z(), -1.0, 1.0)) * 180 / M_PI > cut;
  SKYFIX_LOG_WARN("{}: {:.0f} % of the tracked points are more than max_ray_angle_deg = {} from the vertical and not "
                  "used; {}",
                  name_, 100.0 * tracks_beyond_ / std::max(tracks_seen_, 1L), cut,
                  sees_past ? "give the tracker this rig (klt_tracker `rig`) so it keeps its tracks inside that cone"
                            : "the camera looks that far from the vertical: check the rig's q_body_camera and the "
                              "attitude, or raise max_ray_angle_deg for an oblique camera");
}

// method = "naive": the reference script's step; a failed pair reuses the last step.
msg::Displacement AnchoredOdometry::naive(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b,
                                          const CameraModel& cam, const FrameGeometry& g, double dt) {
  msg::Displacement d = naive_displacement(a, b, cam, camera_heading_deg(prev_->g.q_world_camera), prev_->g.height_m,
                                           o_.ransac_px, o_.min_inliers);
  d.dt_s = dt;
  d.delta_enu.z() = g.height_m + g.ground_m - prev_->g.height_m - prev_->g.ground_m;
  if (d.valid) {
    last_valid_ = d;
    dr_.add(d);
  } else {
    ++failed_;
    if (last_valid_) {
      msg::Displacement reused = *last_valid_;
      reused.dt_s = dt;
      dr_.add(reused);
    }
  }
  return d;
}

// A pair whose images turned otherwise than the attitude (YawCheck): corrected (the pair
// matched again with the new yaw) or refused.
void AnchoredOdometry::check_yaw(Timestamp t, const Eigen::Quaterniond& q_attitude, const std::vector<cv::Point2f>& a,
                                 const std::vector<cv::Point2f>& b, const CameraModel& cam, FrameGeometry& g,
                                 LevelMatches& lm) {
  const double rotation = lm.rotation_deg;
  if (yaw_.correcting()) {
    g.q_world_camera = yaw_.corrected(q_attitude);
    lm = level_matches(a, b, cam, prev_->g.q_world_camera, g.q_world_camera, o_);
  } else {
    lm.reason = fmt::format("the images turned {:.1f} deg against the attitude's yaw", rotation);
  }
  if (yaw_.contradictions() <= 5)
    SKYFIX_LOG_WARN("{}: at t = {:.1f} s the images turned {:+.1f} deg against the attitude's yaw change{}{}", name_,
                    t * 1e-9, rotation,
                    yaw_.correcting() ? fmt::format(": yaw offset now {:+.1f} deg", yaw_.offset_deg())
                                      : std::string(": pair not used"),
                    yaw_.contradictions() == 5 ? " (further ones are counted)" : "");
}

void AnchoredOdometry::anchor(Timestamp t) {
  const msg::GnssFix& f = pending_->fix;
  if (zone_ == 0) zone_ = o_.utm_zone > 0 ? o_.utm_zone : geo::to_utm({f.lat_deg, f.lon_deg}).zone;
  const geo::UtmCoord u = geo::to_utm({f.lat_deg, f.lon_deg}, zone_);
  north_ = u.north;
  // The fix may be older than this frame: carry it forward at the odometry's velocity.
  Eigen::Vector3d p(u.easting_m, u.northing_m, f.alt_m);
  if (last_valid_ && last_valid_->dt_s > 0) p += last_valid_->delta_enu * ((t - pending_->t) * 1e-9 / last_valid_->dt_s);
  const double h = f.h_std_m > 0 ? f.h_std_m : 3.0, v = f.v_std_m > 0 ? f.v_std_m : 5.0;
  dr_.anchor(p, Eigen::Vector3d(h * h, h * h, v * v).asDiagonal());
  // The barometer's zero on the ellipsoid, from the first anchor (a later one would move the
  // ground under the height filter and show as a climb).
  if (dem_ && !baro_offset_m_ && std::isfinite(last_baro_m_)) baro_offset_m_ = p.z() - last_baro_m_;
  pending_.reset();
}

msg::PoseEstimate AnchoredOdometry::pose(const msg::Displacement& d, const FrameGeometry& g) const {
  msg::PoseEstimate p;
  p.status = msg::FixStatus::kOk;
  p.inliers = d.inliers;
  p.heading_deg = camera_heading_deg(g.q_world_camera);
  p.heading_var_deg2 = o_.heading_sigma_deg * o_.heading_sigma_deg;
  const Eigen::Vector3d x = dr_.position();
  p.east_m = x.x();
  p.north_m = x.y();
  p.alt_m = x.z();
  p.covariance_enu = dr_.covariance();
  if (!d.valid && !d.reason.empty()) p.reason = "coasting: " + d.reason;  // a failed pair (not the first frame)
  if (p.reason.empty() && yaw_.offset_deg() != 0)
    p.reason = fmt::format("yaw from the images: the attitude's offset by {:+.1f} deg", yaw_.offset_deg());
  if (dr_.anchored()) {
    p.utm_zone = zone_;
    p.north_hemisphere = north_;
    const geo::LatLon ll = geo::from_utm({x.x(), x.y(), zone_, north_});
    p.lat_deg = ll.lat_deg;
    p.lon_deg = ll.lon_deg;
  } else {
    p.reason = p.reason.empty() ? "not anchored: local frame" : p.reason;
  }
  return p;
}

}  // namespace skyfix
