// Odometry plugins: klt_tracker and homography_odometry, thin adapters over
// estimators/odometry (KltTracker; AnchoredOdometry, which runs the homography odometry).
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <optional>

#include "skyfix/core/base/log.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/core/msg/vision.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/estimators/odometry/anchored_odometry.h"
#include "skyfix/estimators/odometry/klt_tracker.h"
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
  struct Options : AnchoredOdometryOptions {
    std::filesystem::path rig;
    std::string camera = "down";
    double fx = 0, fy = 0, cx = -1, cy = -1;
    static void declare(Schema<Options>& s) {
      s.param("rig", &Options::rig).reads_file()
          .doc("rig file with [camera.NAME] intrinsics and q_body_camera (the mount); without it, fx..cy and a "
               "downward mount");
      s.param("camera", &Options::camera).doc("which camera of the rig");
      s.param("fx", &Options::fx).min(0).unit("px").doc("focal length without a rig (0: needs a rig)");
      s.param("fy", &Options::fy).min(0).unit("px").doc("focal length y without a rig (0: fx)");
      s.param("cx", &Options::cx).unit("px").doc("principal point x without a rig (-1: image centre)");
      s.param("cy", &Options::cy).unit("px").doc("principal point y without a rig (-1: image centre)");
      AnchoredOdometryOptions::declare_fields(s);
    }
  };
  static constexpr const char* kType = "homography_odometry";
  static void declare(ContractBuilder& c) {
    c.doc("metric displacement per frame from tracked points, attitude and barometric height, summed from GNSS")
        .description("Tracked points are de-rotated with the attitude (and the rig's camera mount) and placed on the "
                     "ground plane at the barometric height; a RANSAC homography rejects outliers and the inliers "
                     "give the displacement and its covariance. Positions are summed from the last good GNSS fix "
                     "(or a local frame until one arrives). See estimators/odometry/homography_odometry.h and "
                     "anchored_odometry.h.")
        .input<msg::Matches>("matches", InputPolicy::kAny, "tracks previous -> this frame (klt_tracker)")
        .lossless()
        .input<msg::Attitude>("attitude", InputPolicy::kInterpolate, "body attitude q_world_body at the frame time")
        .input<msg::BaroSample>("height", InputPolicy::kInterpolate, "barometric height at the frame time")
        .input<msg::GnssFix>("gnss", InputPolicy::kAny, "GNSS fixes to anchor at", true)
        .output<msg::PoseEstimate>("pose", "summed position, heading and covariance, at each frame")
        .output<msg::Displacement>("delta", "the displacement since the previous frame, with covariance");
  }

  HomographyOdometryNode(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name), odometry_(o, ctx.name) {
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
      odometry_.add_fix(t, in.get<msg::GnssFix>(3));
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
    std::vector<cv::Point2f> a, b;
    a.reserve(m.matches.size());
    b.reserve(m.matches.size());
    for (const auto& mm : m.matches) {
      a.push_back(m.train.keypoints[mm.trainIdx].pt);
      b.push_back(m.query.keypoints[mm.queryIdx].pt);
    }
    AnchoredOdometry::Step s = odometry_.frame(t, a, b, cam, in.get<msg::Attitude>(1).q_world_body * mount_,
                                               in.get<msg::BaroSample>(2).altitude_m);
    if (s.delta) out.emit(1, Packet::make(t, *s.delta));
    s.pose.source = kType;
    out.emit(0, Packet::make(t, std::move(s.pose)));
  }

  void close(Outputs&) override {
    odometry_.log_summary();
    if (skipped_) SKYFIX_LOG_WARN("{}: {} frames skipped without attitude or height", name_, skipped_);
  }

 private:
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

  Options o_;
  std::string name_;
  std::shared_ptr<const CameraModel> rig_camera_, camera_;
  cv::Size camera_size_;
  Eigen::Quaterniond mount_ = downward_camera_mount();
  AnchoredOdometry odometry_;
  int skipped_ = 0;
};

}  // namespace
}  // namespace skyfix::odometry

SKYFIX_PLUGIN(odometry, "0.1.0", "MIT", "visual odometry: KLT tracking and inertial-aided homography odometry",
              skyfix::make_node_type<skyfix::odometry::KltTrackerNode>(),
              skyfix::make_node_type<skyfix::odometry::HomographyOdometryNode>())
