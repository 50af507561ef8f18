// The ground stereo tracker's online nodes: a detector per camera, the cameras'
// detections joined at one time, pixels to 3D (triangulation or a learned SVR), and a track.
// Thin adapters over estimators/ground/ (blob_detector.h, detection_sync.h, triangulation.h,
// svr_mapper.h, track_filter.h). Over 250 lines: six node types, each an adapter.

#include <cmath>
#include <iterator>

#include "skyfix/core/base/log.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/estimators/ground/blob_detector.h"
#include "skyfix/estimators/ground/detection_sync.h"
#include "skyfix/estimators/ground/dnn_detector.h"
#include "skyfix/estimators/ground/svr_mapper.h"
#include "skyfix/estimators/ground/track_filter.h"
#include "skyfix/estimators/ground/triangulation.h"
#include "skyfix/sensors/camera/camera_model.h"

namespace skyfix::ground {
namespace {

// A detector's Detection2D of the frame `img`, the `frame`-th it has seen (from 0).
template <class Box>
msg::Detection2D detection(const msg::Image& img, std::int64_t frame, const cv::Point2d& centre, const Box& box,
                           double score) {
  msg::Detection2D d;
  d.camera_id = img.camera_id;
  d.frame = frame;
  d.x_px = centre.x, d.y_px = centre.y;
  d.width_px = box.width, d.height_px = box.height;
  d.score = score;
  return d;
}

class BlobDetectorNode final : public Node {
 public:
  using Options = BlobDetectorOptions;
  static constexpr const char* kType = "blob_detector";
  static void declare(ContractBuilder& c) {
    c.doc("detects a drone against the sky: the largest dark (or bright) blob on a running background model")
        .description(
            "estimators/ground/blob_detector.h: a per-pixel running-mean background, updated where no blob is; "
            "the foreground is threshold gray levels darker than it (the frame's mean change removed), opened, "
            "as connected components; the largest between min_area_px and max_area_px is the drone, its centre "
            "the contrast-weighted centroid (sub-pixel). One Detection2D per frame with a blob, none without; "
            "frame counts the frames seen.")
        .input<msg::Image>("image", InputPolicy::kAny, "one camera's frames, in order")
        .output<msg::Detection2D>("detections", "the drone in each frame where it is found");
  }
  BlobDetectorNode(const Options& o, const NodeContext& ctx) : d_(o), name_(ctx.name) {}

  void process(const InputSet& in, Outputs& out) override {
    const auto& img = in.get<msg::Image>(0);
    const auto b = d_.detect(img.pixels);
    ++frames_;
    if (!b) return;
    out.emit("detections", in.timestamp(), detection(img, frames_ - 1, b->centre, b->box, b->score));
    ++found_;
  }
  void close(Outputs&) override { SKYFIX_LOG_INFO("{}: the drone found in {} of {} frames", name_, found_, frames_); }

 private:
  BlobDetector d_;
  std::string name_;
  std::int64_t frames_ = 0, found_ = 0;
};

class DnnDetectorNode final : public Node {
 public:
  using Options = DnnDetectorOptions;
  static constexpr const char* kType = "dnn_detector";
  static void declare(ContractBuilder& c) {
    c.doc("detects a drone with a neural network: an ONNX model (YOLO) run by OpenCV DNN")
        .description(
            "estimators/ground/dnn_detector.h: the frame resized to the network's input, the output decoded "
            "(yolov5 or yolov8 layout), thresholded and non-maximum suppressed; the best box is the drone. One "
            "Detection2D per frame with a box, none without; frame counts the frames seen. The model is the "
            "user's (skyfix ships none); the network loads in open(), before any frame.")
        .input<msg::Image>("image", InputPolicy::kAny, "one camera's frames, in order")
        .output<msg::Detection2D>("detections", "the best box in each frame where one scores above the threshold");
  }
  DnnDetectorNode(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {}
  void open() override { d_ = std::make_unique<DnnDetector>(o_); }

  void process(const InputSet& in, Outputs& out) override {
    const auto& img = in.get<msg::Image>(0);
    const auto found = d_->detect(img.pixels);
    ++frames_;
    if (found.empty()) return;
    out.emit("detections", in.timestamp(), detection(img, frames_ - 1, found[0].centre, found[0].box, found[0].score));
    ++found_;
  }
  void close(Outputs&) override {
    SKYFIX_LOG_INFO("{}: a drone found in {} of {} frames", name_, found_, frames_);
    if (d_ && d_->non_finite())
      SKYFIX_LOG_WARN("{}: {} output rows of {} with a NaN or infinite box or score dropped", name_, d_->non_finite(),
                      o_.model.string());
  }

 private:
  DnnDetectorOptions o_;
  std::string name_;
  std::unique_ptr<DnnDetector> d_;
  std::int64_t frames_ = 0, found_ = 0;
};

constexpr const char* kCameraPorts[] = {"cam0", "cam1", "cam2", "cam3"};
static_assert(std::size(kCameraPorts) == MessageTraits<msg::PixelSet>::kCsvCameras,
              "a PixelSet's CSV has a column pair for each of stereo_sync's camera ports");

class StereoSync final : public Node {
 public:
  using Options = DetectionInterpolatorOptions;
  static constexpr const char* kType = "stereo_sync";
  static void declare(ContractBuilder& c) {
    c.doc("joins two to four cameras' detections of one object at one time")
        .description(
            "The engine pairs the frames (sync inputs): set sync_tolerance_s on this node to the largest time "
            "between two cameras' frames of one instant (below half the frame period; 0: equal timestamps). "
            "Each set is stamped with its earliest frame's time; the later frames' pixels are interpolated to "
            "it (estimators/ground/detection_sync.h). A camera without a detection in the window leaves the set "
            "incomplete: the engine drops it and counts it (--stats).")
        .input<msg::Detection2D>(kCameraPorts[0], InputPolicy::kSync, "the first camera's detections")
        .input<msg::Detection2D>(kCameraPorts[1], InputPolicy::kSync, "the second camera's")
        .input<msg::Detection2D>(kCameraPorts[2], InputPolicy::kSync, "the third camera's", true)
        .input<msg::Detection2D>(kCameraPorts[3], InputPolicy::kSync, "the fourth camera's", true)
        .output<msg::PixelSet>("pixels", "one set per instant every connected camera saw the object");
  }
  StereoSync(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {
    for (int p = 0; p < 4; ++p) {
      if (!ctx.upstream_of(kCameraPorts[p])) continue;
      if (p != cameras_)
        throw Error(name_ + ": connect the camera ports in order (cam0, cam1, then cam2, cam3): " + kCameraPorts[p] +
                    " is connected and " + kCameraPorts[cameras_] + " is not");
      ++cameras_;
    }
    interp_ =
        std::make_unique<DetectionInterpolator>(cameras_, o);
  }

  void process(const InputSet& in, Outputs& out) override {
    const double t = ns_to_seconds(in.timestamp());
    std::vector<TimedPixel> frames;
    msg::PixelSet set;
    for (int p = 0; p < cameras_; ++p) {
      const auto& d = in.get<msg::Detection2D>(static_cast<std::size_t>(p));
      frames.push_back({ns_to_seconds(in[static_cast<std::size_t>(p)].timestamp()), {d.x_px, d.y_px}});
      set.camera_ids.push_back(d.camera_id);
    }
    const SyncedPixels s = interp_->add(t, frames);
    set.pixels = s.pixels;
    set.skew_s = s.skew_s;
    set.interpolated = s.interpolated;
    max_skew_ = std::max(max_skew_, s.skew_s);
    ++sets_;
    interpolated_ += s.interpolated;
    out.emit("pixels", in.timestamp(), set);
  }
  void close(Outputs&) override {
    SKYFIX_LOG_INFO("{}: {} sets of {} cameras, {} interpolated to one time; widest skew {:.1f} ms", name_, sets_,
                    cameras_, interpolated_, max_skew_ * 1e3);
    if (sets_ == 0)
      SKYFIX_LOG_WARN(
          "{}: no set was joined: the cameras' frames never came within sync_tolerance_s of each other (set it on "
          "this node to the largest time between two cameras' frames of one instant; --stats counts the drops)",
          name_);
  }

 private:
  Options o_;
  std::string name_;
  int cameras_ = 0;
  std::unique_ptr<DetectionInterpolator> interp_;
  std::int64_t sets_ = 0, interpolated_ = 0;
  double max_skew_ = 0;
};

class Triangulator final : public Node {
 public:
  struct Options : TriangulationOptions {
    std::filesystem::path rig;
    std::vector<std::string> cameras;
    double sigma_px = 1;
    static void declare(Schema<Options>& s) {
      s.param("rig", &Options::rig).reads_file()
          .required()
          .doc("rig file: the cameras' intrinsics and where they stand ([camera.NAME] centre_m, q_world_camera)");
      s.param("cameras", &Options::cameras)
          .doc(
              "the rig's cameras in the order of the sets' pixels (stereo_sync's cam0, cam1, ...); empty: the "
              "sets' camera ids");
      s.param("sigma_px", &Options::sigma_px).range(1e-3, 100).unit("px").doc("1-sigma error of a detection");
      TriangulationOptions::declare_fields(s);
    }
  };
  static constexpr const char* kType = "triangulator";
  static void declare(ContractBuilder& c) {
    c.doc("triangulates each set of pixels from calibrated cameras to a 3D point with its covariance")
        .description(
            "estimators/ground/triangulation.h: any camera model of the rig (pinhole, fisheye), two or more "
            "views; the point nearest every ray, then a Ceres refinement of the reprojection error and the "
            "covariance from Ceres. A set that fails (a point behind a camera, rays too close to parallel) "
            "emits nothing and is counted, the first few with the reason.")
        .input<msg::PixelSet>("pixels", InputPolicy::kAny, "synchronized pixels (stereo_sync)")
        .output<msg::Track3D>("points", "one point per set (status \"measured\", method \"triangulation\")");
  }
  Triangulator(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {}

  void open() override {
    for (auto& p : load_posed_cameras(o_.rig)) rig_[p.name] = p;
  }

  void process(const InputSet& in, Outputs& out) override {
    const auto& set = in.get<msg::PixelSet>(0);
    std::vector<TriangulationView> views;
    for (std::size_t k = 0; k < set.pixels.size(); ++k) {
      const std::string& id = k < o_.cameras.size() ? o_.cameras[k] : set.camera_ids[k];
      const auto it = rig_.find(id);
      if (it == rig_.end())
        throw Error(name_ + ": camera '" + id + "' is not a posed camera of " + o_.rig.string() +
                    " (it needs [camera." + id + "] with centre_m); name the rig's cameras in `cameras`");
      TriangulationView v;
      v.camera = it->second.model;
      v.q_world_camera = it->second.pose.q_world_camera;
      v.centre = it->second.pose.centre;
      v.pixel = set.pixels[k];
      v.sigma_px = o_.sigma_px;
      views.push_back(v);
    }
    const TriangulatedPoint p = triangulate(views, o_);
    if (!p.ok) {
      if (++failed_ <= 3)
        SKYFIX_LOG_WARN("{}: a set at t = {:.3f} s not triangulated: {}", name_, ns_to_seconds(in.timestamp()), p.why);
      return;
    }
    msg::Track3D t;
    t.position_m = p.position;
    t.covariance = p.covariance;
    t.reprojection_rms_px = p.reprojection_rms_px;
    t.method = "triangulation";
    t.status = "measured";
    out.emit("points", in.timestamp(), t);
  }
  void close(Outputs&) override {
    if (failed_) SKYFIX_LOG_WARN("{}: {} sets not triangulated", name_, failed_);
  }

 private:
  Options o_;
  std::string name_;
  std::map<std::string, PosedCamera> rig_;
  std::int64_t failed_ = 0;
};

class SvrMapperNode final : public Node {
 public:
  struct Options {
    std::filesystem::path model;
    double sigma_m = 0.01;
    static void declare(Schema<Options>& s) {
      s.param("model", &Options::model).reads_file()
          .required()
          .doc("the mapper file `skyfix train-mapper` writes (YAML: scaling and one SVR per axis)");
      s.param("sigma_m", &Options::sigma_m)
          .range(1e-5, 10)
          .unit("m")
          .doc("1-sigma error per axis given to each point (train-mapper prints the test RMSE)");
    }
  };
  static constexpr const char* kType = "svr_mapper";
  static void declare(ContractBuilder& c) {
    c.doc("maps each set of pixels to a 3D point with a learned SVR (no calibration)")
        .description(
            "estimators/ground/svr_mapper.h, the ground stereo tracker paper's method: one epsilon-SVR per axis (RBF kernel) on "
            "standardized pixels, trained on motion capture by `skyfix train-mapper`. It holds only for the "
            "cameras' poses and the volume it was trained in. The sets must carry as many cameras, in the "
            "same order, as the training pixels.")
        .input<msg::PixelSet>("pixels", InputPolicy::kAny, "synchronized pixels (stereo_sync)")
        .output<msg::Track3D>("points", "one point per set (status \"measured\", method \"svr\")");
  }
  SvrMapperNode(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {}
  void open() override { m_ = std::make_unique<SvrMapper>(SvrMapper::load(o_.model)); }

  void process(const InputSet& in, Outputs& out) override {
    const auto& set = in.get<msg::PixelSet>(0);
    if (static_cast<int>(set.pixels.size()) * 2 != m_->inputs())
      throw Error(name_ + ": a set of " + std::to_string(set.pixels.size()) + " cameras, but " + o_.model.string() +
                  " was trained on " + std::to_string(m_->inputs() / 2));
    Eigen::VectorXd x(m_->inputs());
    for (std::size_t k = 0; k < set.pixels.size(); ++k) x.segment<2>(2 * static_cast<int>(k)) = set.pixels[k];
    msg::Track3D t;
    t.position_m = m_->predict(x);
    t.covariance = Eigen::Matrix3d::Identity() * o_.sigma_m * o_.sigma_m;
    t.method = "svr";
    t.status = "measured";
    out.emit("points", in.timestamp(), t);
  }

 private:
  Options o_;
  std::string name_;
  std::unique_ptr<SvrMapper> m_;
};

class TrackFilterNode final : public Node {
 public:
  using Options = TrackFilterOptions;
  static constexpr const char* kType = "track_filter";
  static void declare(ContractBuilder& c) {
    c.doc("a constant-velocity track of 3D points that predicts through occlusions and flags them")
        .description(
            "estimators/ground/track_filter.h: a Kalman filter on position and velocity, updated by each point "
            "with its covariance; outliers gated. With `clock` connected (a camera's frames), it emits the "
            "track at every clock packet: \"ok\" within occluded_after_s of a point, then \"occluded\" "
            "(predicted, its covariance growing), then \"lost\" (no position). Without `clock`, at every point.")
        .input<msg::Track3D>("points", InputPolicy::kAny, "measured points (triangulator, svr_mapper)")
        .input_any("clock", InputPolicy::kAny, "when to emit the track: any stream at the camera rate", true)
        .output<msg::Track3D>("track", "the filtered track with its status and velocity");
  }
  TrackFilterNode(const Options& o, const NodeContext& ctx)
      : f_(o), name_(ctx.name), clocked_(ctx.upstream_of("clock") != nullptr) {}

  void process(const InputSet& in, Outputs& out) override {
    const double t = ns_to_seconds(in.timestamp());
    if (in.has("points")) {
      const auto& p = in.get<msg::Track3D>("points");
      method_ = p.method;
      if (!p.position_m.allFinite() || !p.covariance.allFinite()) {
        if (++unusable_ <= 3)
          SKYFIX_LOG_WARN("{}: a point at t = {:.3f} s without a finite position and covariance; skipped", name_, t);
      } else if (!f_.update(t, p.position_m, p.covariance) && ++gated_ <= 3) {
        SKYFIX_LOG_WARN("{}: a point at t = {:.3f} s gated out (far from the prediction)", name_, t);
      }
      if (clocked_) return;
    }
    const TrackEstimate e = f_.estimate(t);
    if (e.status == TrackStatus::kNone) return;
    msg::Track3D o;
    o.status = to_string(e.status);
    o.method = method_;
    if (e.status != TrackStatus::kLost) {
      o.position_m = e.position, o.covariance = e.covariance, o.velocity_mps = e.velocity;
    }
    ++counts_[o.status];
    out.emit("track", in.timestamp(), o);
  }
  void close(Outputs&) override {
    SKYFIX_LOG_INFO("{}: {} ok, {} occluded, {} lost; {} points gated out, {} without a covariance, {} tracks", name_,
                    counts_["ok"], counts_["occluded"], counts_["lost"], f_.rejected(), unusable_, f_.tracks_started());
  }

 private:
  TrackFilter f_;
  std::string name_;
  bool clocked_ = false;
  std::string method_;
  std::map<std::string, std::int64_t> counts_;
  int gated_ = 0;
  std::int64_t unusable_ = 0;
};

}  // namespace

NodeType blob_detector_type() { return make_node_type<BlobDetectorNode>(); }
NodeType dnn_detector_type() { return make_node_type<DnnDetectorNode>(); }
NodeType stereo_sync_type() { return make_node_type<StereoSync>(); }
NodeType triangulator_type() { return make_node_type<Triangulator>(); }
NodeType svr_mapper_type() { return make_node_type<SvrMapperNode>(); }
NodeType track_filter_type() { return make_node_type<TrackFilterNode>(); }

}  // namespace skyfix::ground
