// Odometry plugins: klt_tracker and homography_odometry, thin adapters over
// estimators/odometry (KltTracker, homography_displacement, DeadReckoning).
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <optional>

#include "skyfix/core/base/log.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/core/msg/vision.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/estimators/odometry/homography_odometry.h"
#include "skyfix/estimators/odometry/klt_tracker.h"
#include "skyfix/estimators/odometry/naive_odometry.h"
#include "skyfix/sensors/camera/gray_image.h"

namespace skyfix::odometry {
namespace {

class KltTrackerNode final : public Node {
 public:
  struct Options : KltOptions {
    std::filesystem::path rig;
    std::string camera = "down";
    double max_ray_angle_deg = HomographyOdometryOptions{}.max_ray_angle_deg;
    static void declare(Schema<Options>& s) {
      KltOptions::declare_fields(s);
      s.param("rig", &Options::rig).reads_file()
          .doc("rig file with [camera.NAME] intrinsics: tracks are kept within max_ray_angle_deg of the optical axis "
               "(give a fisheye rig; without it, the whole image)");
      s.param("camera", &Options::camera).doc("which camera of the rig");
      s.param("max_ray_angle_deg", &Options::max_ray_angle_deg)
          .range(0, 180)
          .unit("deg")
          .doc("with a rig: corners are detected, tracks kept and max_tracks shared only where the ray is at most "
               "this far from the optical axis; the homography_odometry's max_ray_angle_deg, so a fisheye spends its "
               "tracks where the odometry uses them (0: the whole image)");
    }
  };
  static constexpr const char* kType = "klt_tracker";
  static void declare(ContractBuilder& c) {
    c.doc("tracks corners frame to frame: good-features-to-track, pyramidal Lucas-Kanade, forward-backward check")
        .description("Each frame's output pairs the previous frame's points (train) with where they are now (query), "
                     "match i <-> i, extractor \"klt\". The first frame gives an empty set. Lost tracks are replaced "
                     "so that tracks stay spread over a grid x grid layout; with a rig, only within max_ray_angle_deg "
                     "of the optical axis. See estimators/odometry/klt_tracker.h.")
        .input<msg::Image>("image", InputPolicy::kAny, "frames (gray or BGR)")
        .output<msg::Matches>("matches", "tracks previous -> this frame, at the frame's timestamp");
  }
  KltTrackerNode(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name), klt_(o) {
    if (!o_.rig.empty()) rig_camera_ = load_rig_camera(o_.rig, o_.camera);
  }

  void process(const InputSet& in, Outputs& out) override {
    const auto& img = in.get<msg::Image>(0);
    const cv::Mat gray = gray_image(img.pixels);
    if (rig_camera_ && o_.max_ray_angle_deg > 0 && gray.size() != mask_size_) {
      mask_size_ = gray.size();
      klt_.set_mask(ray_cone_mask(*camera_for_frames(rig_camera_, gray.size(), name_ + ": camera." + o_.camera),
                                  o_.max_ray_angle_deg));
    }
    const KltResult r = klt_.track(gray);
    msg::Matches m;
    m.query.extractor = m.train.extractor = "klt";
    m.query.image_size = m.train.image_size = gray.size();
    m.query.image = img;
    m.query.keypoints.reserve(r.current.size());
    m.train.keypoints.reserve(r.previous.size());
    for (std::size_t i = 0; i < r.current.size(); ++i) {
      m.query.keypoints.emplace_back(r.current[i], 1.f, -1.f, 0.f, 0, static_cast<int>(r.ids[i]));
      m.train.keypoints.emplace_back(r.previous[i], 1.f, -1.f, 0.f, 0, static_cast<int>(r.ids[i]));
      m.matches.emplace_back(static_cast<int>(i), static_cast<int>(i), 0.f);
    }
    out.emit(0, Packet::make(in.timestamp(), std::move(m)));
  }

 private:
  Options o_;
  std::string name_;
  KltTracker klt_;
  std::shared_ptr<const CameraModel> rig_camera_;
  cv::Size mask_size_;
};

class HomographyOdometryNode final : public Node {
 public:
  struct Options : HomographyOdometryOptions {
    std::filesystem::path rig;
    std::string camera = "down";
    double fx = 0, fy = 0, cx = -1, cy = -1;
    double ground_height_m = 0;
    bool reanchor = true;
    double max_gnss_sigma_m = 5;
    int utm_zone = 0;
    double coast_sigma_mps = 2;
    std::string coast = "velocity";
    std::string method = "homography";
    static void declare(Schema<Options>& s) {
      s.param("rig", &Options::rig).reads_file()
          .doc("rig file with [camera.NAME] intrinsics and q_body_camera (the mount); without it, fx..cy and a "
               "downward mount");
      s.param("camera", &Options::camera).doc("which camera of the rig");
      s.param("fx", &Options::fx).min(0).unit("px").doc("focal length without a rig (0: needs a rig)");
      s.param("fy", &Options::fy).min(0).unit("px").doc("focal length y without a rig (0: fx)");
      s.param("cx", &Options::cx).unit("px").doc("principal point x without a rig (-1: image centre)");
      s.param("cy", &Options::cy).unit("px").doc("principal point y without a rig (-1: image centre)");
      HomographyOdometryOptions::declare_fields(s);
      s.param("ground_height_m", &Options::ground_height_m)
          .range(-1e4, 1e4)
          .unit("m")
          .doc("height of the ground above the barometer's zero (take-off point): height above ground = baro - this");
      s.param("reanchor", &Options::reanchor)
          .doc("re-anchor at every good GNSS fix (false: only at the first one, pure odometry after it)");
      s.param("max_gnss_sigma_m", &Options::max_gnss_sigma_m)
          .range(0, 1e4)
          .unit("m")
          .doc("a GNSS fix is good for anchoring when its horizontal 1-sigma is at most this (0 unknown: good)");
      s.param("utm_zone", &Options::utm_zone).range(0, 60).doc("UTM zone of the output (0: the first fix's)");
      s.param("coast_sigma_mps", &Options::coast_sigma_mps)
          .range(0, 1000)
          .unit("m/s")
          .doc("when a frame pair fails, the position coasts (see coast); its 1-sigma grows this fast");
      s.param("method", &Options::method)
          .choices({"homography", "naive"})
          .doc("homography: de-rotated ground-plane odometry (see the description); naive: the naive OpenCV script, "
               "the reference to compare with on the same matches (raw-pixel homography, the principal point's "
               "motion x height / f turned by the heading, roll and pitch ignored, a failed pair reuses the last "
               "step; estimators/odometry/naive_odometry.h). The yaw check and coast apply to homography only");
      s.param("coast", &Options::coast)
          .choices({"velocity", "heading"})
          .doc("how a failed frame pair coasts: at the last velocity (a multirotor), or along the camera's heading "
               "(a fixed wing, which flies where it points): the mean of the two frames' heading velocities, each at "
               "the ground speed flown on that course before (wind makes the legs' speeds differ; the last speed "
               "where that course was not flown), so a turn between the frames shortens the step");
    }
  };
  static constexpr const char* kType = "homography_odometry";
  static void declare(ContractBuilder& c) {
    c.doc("metric displacement per frame from tracked points, attitude and barometric height, summed from GNSS")
        .description("Tracked points are de-rotated with the attitude (and the rig's camera mount) and placed on the "
                     "ground plane at the barometric height; a RANSAC homography rejects outliers and the inliers "
                     "give the displacement and its covariance. Positions are summed from the last good GNSS fix "
                     "(or a local frame until one arrives). See estimators/odometry/homography_odometry.h.")
        .input<msg::Matches>("matches", InputPolicy::kAny, "tracks previous -> this frame (klt_tracker)")
        .lossless()
        .input<msg::Attitude>("attitude", InputPolicy::kInterpolate, "body attitude q_world_body at the frame time")
        .input<msg::BaroSample>("height", InputPolicy::kInterpolate, "barometric height at the frame time")
        .input<msg::GnssFix>("gnss", InputPolicy::kAny, "GNSS fixes to anchor at", true)
        .output<msg::PoseEstimate>("pose", "summed position, heading and covariance, at each frame")
        .output<msg::Displacement>("delta", "the displacement since the previous frame, with covariance");
  }

  HomographyOdometryNode(const Options& o, const NodeContext& ctx)
      : o_(o),
        name_(ctx.name),
        dr_(o.heading_sigma_deg),
        height_(o.height_smoothing_s, o.height_sigma_m),
        yaw_(o) {
    if (!o_.rig.empty()) {
      rig_camera_ = load_rig_camera(o_.rig, o_.camera);
      mount_ = load_rig_mounts(o_.rig).at(o_.camera);
    } else if (o_.fx <= 0) {
      throw Error("homography_odometry needs the camera: set `rig` (a rig file) or `fx` (pinhole focal length, px)");
    }
  }

  void process(const InputSet& in, Outputs& out) override {
    const Timestamp t = in.timestamp();
    if (in.trigger_port() == 3) {
      const auto& g = in.get<msg::GnssFix>(3);
      if (o_.max_gnss_sigma_m > 0 && g.h_std_m > o_.max_gnss_sigma_m) return;
      if (!o_.reanchor && (dr_.anchored() || pending_)) return;
      pending_ = PendingFix{t, g};
      return;
    }
    const auto& m = in.get<msg::Matches>(0);
    const CameraModel& cam = camera_for(m.query.image_size);
    if (!in.has(1) || !in.has(2)) {
      if (skipped_++ == 0)
        SKYFIX_LOG_WARN("{}: no {} at frame t = {} ns: frames are skipped until both attitude and height arrive", name_,
                     in.has(1) ? "height" : "attitude", t);
      return;
    }
    const Eigen::Quaterniond q_attitude = in.get<msg::Attitude>(1).q_world_body * mount_;
    FrameGeometry g{yaw_.corrected(q_attitude), in.get<msg::BaroSample>(2).altitude_m - o_.ground_height_m};
    msg::Displacement d;
    if (!prev_) {
      g.height_m = height_.update(g.height_m, NAN, 0);
    } else {
      std::vector<cv::Point2f> a, b;
      a.reserve(m.matches.size());
      b.reserve(m.matches.size());
      for (const auto& mm : m.matches) {
        a.push_back(m.train.keypoints[mm.trainIdx].pt);
        b.push_back(m.query.keypoints[mm.queryIdx].pt);
      }
      const double dt = (t - prev_->t) * 1e-9;
      d = o_.method == "naive" ? naive(a, b, cam, g, dt) : homography(t, q_attitude, a, b, cam, g, dt);
      out.emit(1, Packet::make(t, d));
    }
    prev_ = Prev{t, g};
    if (pending_ && pending_->t <= t) anchor(t);
    out.emit(0, Packet::make(t, pose(d, g)));
  }

  void close(Outputs&) override {
    SKYFIX_LOG_INFO("{}: {} frame pairs failed and {}; {:.0f} m since the last anchor", name_, failed_,
                 o_.method == "naive" ? "reused the last step" : "coasted",
                 dr_.distance_m());
    if (skipped_) SKYFIX_LOG_WARN("{}: {} frames skipped without attitude or height", name_, skipped_);
    if (yaw_.contradictions())
      SKYFIX_LOG_WARN("{}: {} frame pairs contradicted the attitude's yaw ({}); yaw offset at the end {:.1f} deg", name_,
                   yaw_.contradictions(), yaw_.correcting() ? "corrected from the images" : "not used",
                   yaw_.offset_deg());
  }

 private:
  struct Prev {
    Timestamp t;
    FrameGeometry g;
  };
  struct PendingFix {
    Timestamp t;
    msg::GnssFix fix;
  };

  // method = "homography": the pair's displacement (yaw checked, height filtered, `g` updated),
  // summed, or coasted when the pair fails.
  msg::Displacement homography(Timestamp t, const Eigen::Quaterniond& q_attitude, const std::vector<cv::Point2f>& a,
                               const std::vector<cv::Point2f>& b, const CameraModel& cam, FrameGeometry& g,
                               double dt) {
    LevelMatches lm = level_matches(a, b, cam, prev_->g.q_world_camera, g.q_world_camera, o_);
    warn_if_tracks_wasted(lm, cam);
    if (yaw_.contradicts(lm)) check_yaw(t, q_attitude, a, b, cam, g, lm);
    g.height_m = height_.update(g.height_m, lm.reason.empty() ? lm.scale_ratio : NAN, dt);
    msg::Displacement d = metric_displacement(lm, prev_->g.height_m, g.height_m, height_.sigma_m(), o_);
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
  void warn_if_tracks_wasted(const LevelMatches& lm, const CameraModel& cam) {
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
  msg::Displacement naive(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b, const CameraModel& cam,
                          const FrameGeometry& g, double dt) {
    msg::Displacement d = naive_displacement(a, b, cam, camera_heading_deg(prev_->g.q_world_camera),
                                             prev_->g.height_m, o_.ransac_px, o_.min_inliers);
    d.dt_s = dt;
    d.delta_enu.z() = g.height_m - prev_->g.height_m;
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
  void check_yaw(Timestamp t, const Eigen::Quaterniond& q_attitude, const std::vector<cv::Point2f>& a,
                 const std::vector<cv::Point2f>& b, const CameraModel& cam, FrameGeometry& g, LevelMatches& lm) {
    const double rotation = lm.rotation_deg;
    if (yaw_.correcting()) {
      g.q_world_camera = yaw_.corrected(q_attitude);
      lm = level_matches(a, b, cam, prev_->g.q_world_camera, g.q_world_camera, o_);
    } else {
      lm.reason = fmt::format("the images turned {:.1f} deg against the attitude's yaw", rotation);
    }
    if (yaw_.contradictions() <= 5)
      SKYFIX_LOG_WARN("{}: at t = {:.1f} s the images turned {:+.1f} deg against the attitude's yaw change{}{}", name_,
                   t * 1e-9, rotation, yaw_.correcting() ? fmt::format(": yaw offset now {:+.1f} deg", yaw_.offset_deg())
                                                         : std::string(": pair not used"),
                   yaw_.contradictions() == 5 ? " (further ones are counted)" : "");
  }

  const CameraModel& camera_for(cv::Size size) {
    if (camera_ && camera_size_ == size) return *camera_;
    camera_size_ = size;
    if (rig_camera_) {
      // Frames downscaled from the rig's resolution (image_folder max_size_px) scale the intrinsics.
      camera_ = camera_for_frames(rig_camera_, size, name_ + ": camera." + o_.camera);
    } else {
      camera_ = make_camera("pinhole", size.width, size.height, o_.fx, o_.fy > 0 ? o_.fy : o_.fx,
                            o_.cx >= 0 ? o_.cx : (size.width - 1) / 2.0, o_.cy >= 0 ? o_.cy : (size.height - 1) / 2.0,
                            {});
    }
    return *camera_;
  }

  void anchor(Timestamp t) {
    const msg::GnssFix& f = pending_->fix;
    if (zone_ == 0) zone_ = o_.utm_zone > 0 ? o_.utm_zone : geo::to_utm({f.lat_deg, f.lon_deg}).zone;
    const geo::UtmCoord u = geo::to_utm({f.lat_deg, f.lon_deg}, zone_);
    north_ = u.north;
    // The fix may be older than this frame: carry it forward at the odometry's velocity.
    Eigen::Vector3d p(u.easting_m, u.northing_m, f.alt_m);
    if (last_valid_ && last_valid_->dt_s > 0) p += last_valid_->delta_enu * ((t - pending_->t) * 1e-9 / last_valid_->dt_s);
    const double h = f.h_std_m > 0 ? f.h_std_m : 3.0, v = f.v_std_m > 0 ? f.v_std_m : 5.0;
    dr_.anchor(p, Eigen::Vector3d(h * h, h * h, v * v).asDiagonal());
    pending_.reset();
  }

  msg::PoseEstimate pose(const msg::Displacement& d, const FrameGeometry& g) const {
    msg::PoseEstimate p;
    p.source = kType;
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

  Options o_;
  std::string name_;
  std::shared_ptr<const CameraModel> rig_camera_, camera_;
  long tracks_seen_ = 0, tracks_beyond_ = 0;
  int pairs_seen_ = 0;
  bool cone_warned_ = false;
  cv::Size camera_size_;
  Eigen::Quaterniond mount_ = downward_camera_mount();
  DeadReckoning dr_;
  HeightFilter height_;
  YawCheck yaw_;
  std::optional<Prev> prev_;
  std::optional<PendingFix> pending_;
  std::optional<msg::Displacement> last_valid_;
  int zone_ = 0;
  bool north_ = true;
  int failed_ = 0;
  int skipped_ = 0;
};

}  // namespace
}  // namespace skyfix::odometry

SKYFIX_PLUGIN(odometry, "0.1.0", "MIT", "visual odometry: KLT tracking and inertial-aided homography odometry",
              skyfix::make_node_type<skyfix::odometry::KltTrackerNode>(),
              skyfix::make_node_type<skyfix::odometry::HomographyOdometryNode>())
