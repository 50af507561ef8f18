// The ground stereo tracker's nodes: multi-camera labels and their reconstruction here;
// the online stereo nodes in stereo.cc.
// Thin adapters over sensors/io/multiview_dataset.h and estimators/ground/. Over 250 lines:
// two node types, with their declarations and docs.

#include <cmath>
#include <fstream>

#include "skyfix/core/base/log.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/estimators/ground/multiview_job.h"
#include "skyfix/sensors/io/multiview_dataset.h"

namespace skyfix::ground {
namespace {

// A camera's frame on its own clock: (frame - 1) / fps, plus the camera's index in ns so that
// frames of several cameras at one instant keep one order on the single output.
Timestamp frame_time(const MultiviewCamera& c, int frame, std::size_t index) {
  const double fps = c.fps > 0 ? c.fps : 30.0;
  return seconds_to_ns((frame - 1) / fps) + static_cast<Timestamp>(index);
}

class MultiviewLabels final : public Node {
 public:
  struct Options {
    std::filesystem::path path;
    std::filesystem::path calibration;
    static void declare(Schema<Options>& s) {
      s.param("path", &Options::path).reads_dir()
          .required()
          .doc(
              "data set folder in the drone-tracking-datasets layout: cameras.txt, detections/<id>.txt, optional "
              "trajectory/rtk.txt, camera-locations/campos.txt, sync_alpha/beta.csv (sensors/io/multiview_dataset.h)");
      s.param("calibration", &Options::calibration).reads_dir()
          .doc("folder of <device>/<device>*.json intrinsics; \"\": path/calibration, then path/../calibration");
    }
  };
  static constexpr const char* kType = "multiview_labels";
  static void declare(ContractBuilder& c) {
    c.doc("reads the 2D labels of a multi-camera drone-tracking data set, one detection per camera frame")
        .description(
            "Every camera's labels in time order on its own clock, (frame - 1) / fps from the calibration: the "
            "cameras are not synchronized, so times of different cameras do not correspond (the reconstruction "
            "estimates how they do). Frames labelled \"0 0\" (not seen) emit nothing. Detection2D.frame is the "
            "camera's frame number.")
        .output<msg::Detection2D>("detections", "one per labelled frame of each camera");
  }
  MultiviewLabels(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {}

  void open() override {
    d_ = read_multiview_dataset(o_.path, o_.calibration);
    next_.assign(d_.cameras.size(), 0);
    for (const auto& c : d_.cameras) {
      SKYFIX_LOG_INFO("{}: {} ({}, {} fps): {} labelled frames, calibration {}", name_, c.id, c.device, c.fps, c.seen(),
                      c.calibration_file.string());
      if (c.repeated_rows)
        SKYFIX_LOG_WARN("{}: {}: {} label rows repeat an earlier frame; the first label of each frame is kept", name_,
                        c.id, c.repeated_rows);
    }
  }

  bool produce(Outputs& out) override {
    // The camera whose next seen frame comes first on the (unsynchronized) clocks.
    int best = -1;
    Timestamp t_best = 0;
    for (std::size_t c = 0; c < d_.cameras.size(); ++c) {
      const auto& cam = d_.cameras[c];
      while (next_[c] < cam.pixels.size() && !std::isfinite(cam.pixels[next_[c]].x())) ++next_[c];
      if (next_[c] >= cam.pixels.size()) continue;
      const Timestamp t = frame_time(cam, cam.first_frame + static_cast<int>(next_[c]), c);
      if (best < 0 || t < t_best) best = static_cast<int>(c), t_best = t;
    }
    if (best < 0) return false;
    const auto& cam = d_.cameras[best];
    const auto k = next_[best]++;
    msg::Detection2D det;
    det.camera_id = cam.id;
    det.frame = cam.first_frame + static_cast<std::int64_t>(k);
    det.x_px = cam.pixels[k].x();
    det.y_px = cam.pixels[k].y();
    det.score = 1;
    out.emit("detections", t_best, det);
    return true;
  }

 private:
  Options o_;
  std::string name_;
  MultiviewDataset d_;
  std::vector<std::size_t> next_;
};

class MultiviewReconstruction final : public Node {
 public:
  struct Options {
    std::filesystem::path path;
    std::filesystem::path dataset;
    std::filesystem::path calibration;
    std::string reference;
    std::string surveyed = "auto";
    bool align = true;
    int knot_step = MultiviewOptions{}.knot_step;
    double accel_sigma = MultiviewOptions{}.accel_sigma;
    double detection_sigma_px = MultiviewOptions{}.detection_sigma_px;
    double huber_px = MultiviewOptions{}.huber_px;
    double sync_max_offset_s = SyncOptions{}.max_offset_s;
    double sync_threshold_px = SyncOptions{}.threshold_px;
    double time_segment_s = MultiviewOptions{}.time_segment_s;
    double max_camera_rms_px = MultiviewOptions{}.max_camera_rms_px;
    double min_explained = MultiviewOptions{}.min_explained;
    bool sync_to_trajectory = MultiviewOptions{}.sync_to_trajectory;
    bool refine_focal = MultiviewOptions{}.refine_focal;
    double focal_sigma = MultiviewOptions{}.focal_sigma;
    static void declare(Schema<Options>& s) {
      s.param("path", &Options::path).writes_file()
          .required()
          .doc(
              "trajectory CSV (frame, time_s, east_m, north_m, up_m, distance_m); beside it the JSON report (.json) "
              "and a top view (.png)");
      s.param("dataset", &Options::dataset).reads_dir()
          .doc(
              "data set folder for the intrinsics, survey and reference track; \"\": the `path` of the "
              "multiview_labels node feeding `detections`");
      s.param("calibration", &Options::calibration).reads_dir()
          .doc("intrinsics folder (as multiview_labels); \"\": found beside the data set");
      s.param("reference", &Options::reference)
          .doc("reference camera id (its clock is the time line); \"\": most detections");
      s.param("surveyed", &Options::surveyed)
          .choices({"auto", "on", "off"})
          .doc(
              "surveyed camera centres (camera-locations/campos.txt): auto uses them when present; off reconstructs "
              "from the labels alone (scale and frame then come from the alignment)");
      s.param("align", &Options::align)
          .doc("align to the data set's reference track (trajectory/rtk.txt) and report the distance");
      s.param("knot_step", &Options::knot_step).range(1, 100).doc("reference frames between trajectory knots");
      s.param("accel_sigma", &Options::accel_sigma)
          .range(1e-4, 10)
          .doc("motion prior: 1-sigma acceleration in camera-layout sizes per s^2 (0.5: about 15-25 m/s^2 over 100 m; "
               "too stiff shows as a large reprojection error of the reference camera)");
      s.param("detection_sigma_px", &Options::detection_sigma_px).range(0.01, 100).unit("px").doc("1-sigma of a label");
      s.param("huber_px", &Options::huber_px).range(0.1, 1000).unit("px").doc("robust loss of the detections");
      s.param("sync_max_offset_s", &Options::sync_max_offset_s)
          .min(0)
          .unit("s")
          .doc("largest start offset between two cameras searched; 0: the whole overlap");
      s.param("sync_threshold_px", &Options::sync_threshold_px)
          .range(0.1, 100)
          .unit("px")
          .doc("epipolar threshold of the sync search and the first pair");
      s.param("time_segment_s", &Options::time_segment_s)
          .range(0, 3600)
          .unit("s")
          .doc(
              "a variable frame rate: each camera's time map may bend, an offset per this many seconds of its video, "
              "kept when it lowers the camera's error by 10 %; 0: straight maps only");
      s.param("max_camera_rms_px", &Options::max_camera_rms_px)
          .range(0, 1000)
          .unit("px")
          .doc(
              "a camera above this reprojection RMS after the adjustment is left out (worst first) and the rest adjusted "
              "again; the reference above it fails the run; 0: keep every camera");
      s.param("min_explained", &Options::min_explained)
          .range(0, 1)
          .doc("refuse a reconstruction that explains less than this fraction of its posed cameras' detections");
      s.param("sync_to_trajectory", &Options::sync_to_trajectory)
          .doc("sync a camera the pairwise search could not place against the trajectory of the others (PnP)");
      s.param("refine_focal", &Options::refine_focal)
          .doc("adjust each camera's focal length once all are posed (a calibration from another session or mode)");
      s.param("focal_sigma", &Options::focal_sigma)
          .range(1e-4, 0.3)
          .doc("1-sigma of the focal length's prior, relative to the calibration's (refine_focal)");
    }
  };
  static constexpr const char* kType = "multiview_reconstruction";
  static void declare(ContractBuilder& c) {
    c.doc("reconstructs a drone's 3D trajectory from unsynchronized cameras with unknown poses")
        .description(
            "Collects the detections and, at the end of the run, estimates each camera's sync (j = alpha i + beta), "
            "the camera poses (essential matrix, PnP) and the trajectory (Ceres bundle adjustment with a motion "
            "prior), with the surveyed camera centres when present; then aligns it to the reference track by a "
            "similarity and writes the trajectory and a JSON report. See estimators/ground/multiview.h and "
            "docs/ground-tracker.md.")
        .input<msg::Detection2D>("detections", InputPolicy::kAny, "labels or detections of every camera (frame set)")
        .output<msg::Track3D>("track", "the trajectory at the end of the run, on the reference camera's clock");
  }

  MultiviewReconstruction(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {
    // The labels node's own options, bound as it binds them (its paths resolved the same way).
    const auto* up = ctx.upstream_of("detections");
    if (o_.dataset.empty() && up && up->type == MultiviewLabels::kType && up->params) {
      const auto labels = Schema<MultiviewLabels::Options>::get().bind(*up->params);
      o_.dataset = labels.path;
      if (o_.calibration.empty()) o_.calibration = labels.calibration;
    }
    if (o_.dataset.empty())
      throw Error(name_ + ": set `dataset` (the data set folder), or feed `detections` from a multiview_labels node");
  }

  void open() override {
    d_ = read_multiview_dataset(o_.dataset, o_.calibration);
    for (auto& c : d_.cameras) {
      index_[c.id] = &c;
      std::fill(c.pixels.begin(), c.pixels.end(), Eigen::Vector2d::Constant(NAN));  // what comes in counts
    }
  }

  void process(const InputSet& in, Outputs&) override {
    const auto& det = in.get<msg::Detection2D>(0);
    const auto it = index_.find(det.camera_id);
    if (it == index_.end() || det.frame < 0) {
      ++ignored_;
      return;
    }
    MultiviewCamera& c = *it->second;
    const long k = static_cast<long>(det.frame) - c.first_frame;
    if (k < 0) {
      ++ignored_;
      return;
    }
    if (k >= static_cast<long>(c.pixels.size())) c.pixels.resize(k + 1, Eigen::Vector2d::Constant(NAN));
    c.pixels[k] = {det.x_px, det.y_px};
    ++received_;
  }

  void close(Outputs& out) override {
    if (ignored_)
      SKYFIX_LOG_WARN("{}: {} detections of unknown cameras or without a frame number ignored", name_, ignored_);
    MultiviewJobOptions jo;
    jo.surveyed = o_.surveyed;
    jo.reference = o_.reference;
    jo.align = o_.align;
    auto& r = jo.reconstruction;
    r.knot_step = o_.knot_step;
    r.accel_sigma = o_.accel_sigma;
    r.detection_sigma_px = o_.detection_sigma_px;
    r.huber_px = o_.huber_px;
    r.sync.max_offset_s = o_.sync_max_offset_s;
    r.sync.threshold_px = o_.sync_threshold_px;
    r.time_segment_s = o_.time_segment_s;
    r.max_camera_rms_px = o_.max_camera_rms_px;
    r.min_explained = o_.min_explained;
    r.sync_to_trajectory = o_.sync_to_trajectory;
    r.refine_focal = o_.refine_focal;
    r.focal_sigma = o_.focal_sigma;
    r.progress = [this](const std::string& s) { SKYFIX_LOG_INFO("{}: {}", name_, s); };
    SKYFIX_LOG_INFO("{}: reconstructing from {} detections of {} cameras", name_, received_, d_.cameras.size());
    const MultiviewJobResult res = run_multiview_job(d_, jo);
    write_multiview_trajectory(o_.path, res);
    std::filesystem::path json = o_.path;
    json.replace_extension(".json");
    std::ofstream(json) << multiview_report_json(d_, res);
    std::filesystem::path png = o_.path;
    write_multiview_picture(png.replace_extension(".png"), d_, res);
    if (!res.refused.empty())
      throw Error(name_ + ": " + res.refused + ". Not a measurement: the reconstruction or its alignment is "
                  "degenerate (docs/ground-tracker.md, \"Refusals\"); what was found is in " + json.string() + " and " +
                  png.string());
    if (res.aligned && res.timed.ok)
      SKYFIX_LOG_INFO("{}: {} points; at the same time as the reference track: median {:.3f} m, p90 {:.3f} m (clock "
                      "offset {:.3f} s); across it: median {:.3f} m; {}, {} and {}",
                      name_, res.points.size(), res.timed.median_m, res.timed.p90_m, res.timed.offset_s,
                      res.alignment.median_m, o_.path.string(), json.string(), png.string());
    else if (res.aligned)
      SKYFIX_LOG_INFO("{}: {} points, distance to the reference track median {:.3f} m, p90 {:.3f} m (across the "
                      "track: it has no time stamps, so an error along it is not measured); {}, {} and {}",
                      name_, res.points.size(), res.alignment.median_m, res.alignment.p90_m, o_.path.string(),
                      json.string(), png.string());
    else
      SKYFIX_LOG_INFO("{}: {} points (not aligned: no reference track); {}, {} and {}", name_, res.points.size(),
                      o_.path.string(), json.string(), png.string());
    const auto& m = res.reconstruction;
    for (std::size_t k = 0; k < res.points.size(); ++k) {
      if (!std::isfinite(m.times_s[k])) continue;  // the reference camera has no frame rate
      msg::Track3D t;
      t.position_m = res.points[k];
      t.method = "multiview";
      out.emit("track", seconds_to_ns(m.times_s[k]), t);
    }
  }

 private:
  Options o_;
  std::string name_;
  MultiviewDataset d_;
  std::map<std::string, MultiviewCamera*> index_;
  long received_ = 0, ignored_ = 0;
};

}  // namespace

// stereo.cc
NodeType blob_detector_type();
NodeType dnn_detector_type();
NodeType stereo_sync_type();
NodeType triangulator_type();
NodeType svr_mapper_type();
NodeType track_filter_type();

}  // namespace skyfix::ground

SKYFIX_PLUGIN(ground, "0.1.0", "MIT",
              "the ground stereo tracker: detection, sync, triangulation or SVR, tracking; multi-camera reconstruction",
              skyfix::make_node_type<skyfix::ground::MultiviewLabels>(),
              skyfix::make_node_type<skyfix::ground::MultiviewReconstruction>(), skyfix::ground::blob_detector_type(),
              skyfix::ground::dnn_detector_type(), skyfix::ground::stereo_sync_type(),
              skyfix::ground::triangulator_type(), skyfix::ground::svr_mapper_type(),
              skyfix::ground::track_filter_type())
