// A drone's 3D trajectory from unsynchronized cameras with unknown poses, from their 2D
// detections and intrinsics only (the upstream work behind drone-tracking-datasets: Albl et al.,
// arXiv:2003.04784). Issue 13, part 5.
//
//   std::vector<MultiviewView> views = ...;       // per camera: model, fps, detections per frame
//   MultiviewResult r = reconstruct_multiview(views);
//   r.points[k] at r.times_s[k] (reference camera's clock); r.cameras[c].q_world_camera, centre
//
// Steps:
//   1. Sync: each camera against the reference (the one with the most detections) by
//      estimate_sync (frame_sync.h): frame i of the reference is frame alpha i + beta of it.
//   2. One time line: the reference camera's frames; the trajectory is a chain of knots every
//      `knot_step` reference frames, linear in between, so that a detection at any camera's
//      frame is a point of the chain at a fractional reference frame.
//   3. The first pair: the reference and the camera that agrees with it most; the essential
//      matrix (5-point RANSAC) of their synced rays gives the relative pose; its baseline is the
//      unit of length. Knots are triangulated (triangulation.h) where two posed cameras see.
//   4. Every other camera in turn (most shared knots first): its pose from the knots it sees
//      (PnP RANSAC, then refined), and the knots re-triangulated with it. A camera the pairwise
//      sync could not place (it never sees the drone when the reference does, or its offset
//      gives no pose) is synced against the trajectory itself: the offset whose knots give the
//      most PnP inliers.
//   5. Bundle adjustment (Ceres) over the camera poses and the knots (and, once every camera is
//      posed, each camera's focal length under a prior): the angular error of every
//      detection (in pixels on the tangent plane of its ray, so any lens model serves) with a
//      Huber loss, and a motion prior on the knots' acceleration. The reference camera is fixed;
//      the first pair's baseline stays 1 (the gauge).
//   6. Each camera's time map again against the whole trajectory (rate and offset; then, for a
//      variable frame rate, an offset every `time_segment_s`), and the adjustment again. A
//      camera still above `max_camera_rms_px` is left out, worst first, and the rest adjusted
//      again; the reason goes in its `why`.
//   7. With surveyed camera centres (campos.txt), the solution is moved onto them by a similarity
//      and adjusted again with each centre held to its survey by `surveyed_sigma_m`: metric, in
//      the survey's frame. Without them, the scale is the first baseline.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "skyfix/estimators/ground/frame_sync.h"
#include "skyfix/sensors/camera/camera_model.h"

namespace skyfix {

struct MultiviewView {
  std::string id;
  std::shared_ptr<const CameraModel> camera;
  double fps = 0;  // nominal frame rate (the sync's alpha is the ratio of the rates); 0: unknown
  int first_frame = 1;
  std::vector<Eigen::Vector2d> pixels;  // per frame from first_frame; NaN where not seen
};

struct MultiviewOptions {
  int reference = -1;  // camera index; -1: the one with the most detections
  SyncOptions sync;
  int knot_step = 2;              // reference frames between trajectory knots
  double huber_px = 3;            // robust loss of the detections
  double detection_sigma_px = 2;  // 1-sigma of a detection (labels, a detector's centre)
  // The motion prior: 1-sigma of the drone's acceleration, in units of the camera layout's
  // size (RMS distance of the camera centres from their centroid) per s^2. 0.5 is about 15-25
  // m/s^2 for cameras spread over 100 m: loose, it bridges gaps and the detections decide. A
  // prior stiffer than the flight shows as a large reprojection error of the reference camera
  // (0.05 failed so on a simulated flight at up to 25 m/s^2; dataset 3 is the same at both).
  double accel_sigma = 0.5;
  double min_ray_angle_deg = 2;  // a knot needs two rays this far apart
  int ba_iterations = 60;
  // After the adjustment, each camera's (alpha, beta) again, against the whole trajectory
  // (rate +-2e-3, offset +-2 frames at the middle of its detections), then the adjustment once more.
  bool refine_time = true;
  // Variable frame rates (phones): after the refinement, a camera's time map may bend, an offset
  // (+-3 frames) every `time_segment_s` seconds of its video, linear in between; kept when it
  // lowers that camera's robust error by 10 % or more. 0: one straight map per camera.
  double time_segment_s = 10;
  // A camera whose reprojection RMS after the adjustment exceeds this is left out (worst first)
  // and the others adjusted again: its labels, calibration or time map do not fit them. The
  // reference camera cannot be left out; then the reconstruction fails. 0: keep every camera.
  double max_camera_rms_px = 6;
  // The reconstruction is refused (Error) when the trajectory explains fewer than this fraction
  // of the posed cameras' detections, or when two posed cameras come out within 1 % of the
  // camera layout of each other.
  double min_explained = 0.3;
  // Once every camera is posed, each camera's focal length is adjusted too (a calibration from
  // another session, a zoom left off its end stop), under a prior of focal_sigma (relative),
  // within 30 %.
  bool refine_focal = true;
  double focal_sigma = 0.05;
  // Cameras the pairwise sync could not place are synced against the trajectory (step 4).
  bool sync_to_trajectory = true;
  // Surveyed camera centres, or empty. Rows are taken in camera order unless, with four or more
  // cameras posed, another assignment fits a similarity at least twice as well (then it is
  // used, and said).
  std::vector<Eigen::Vector3d> surveyed_centres;
  double surveyed_sigma_m = 0.05;
  std::function<void(const std::string&)> progress;  // one line per step
  // A sync already estimated (MultiviewResult::cameras[c].sync of an earlier run, per camera):
  // used as given, not searched again.
  std::vector<SyncEstimate> given_sync;
};

struct MultiviewCameraResult {
  std::string id;
  SyncEstimate sync;  // against the reference (the reference: alpha 1, beta 0); refined when refine_time
  double searched_alpha = NAN, searched_beta = NAN;  // the pairwise search's, before refinement
  std::string sync_method;  // "pairwise" (against the reference), "trajectory", "given", "reference"
  int time_segments = 0;    // > 0: the time map bends (variable frame rate), an offset per segment
  double time_bend_frames = 0;  // the largest |offset| of the bend
  bool posed = false;
  std::string why;  // when not posed
  Eigen::Quaterniond q_world_camera = Eigen::Quaterniond::Identity();
  Eigen::Vector3d centre = Eigen::Vector3d::Constant(NAN);
  int observations = 0;  // detections in the adjustment
  double reprojection_rms_px = NAN;
  double focal_scale = 1;  // the adjusted focal length / the calibration's (refine_focal)
};

struct MultiviewResult {
  int reference = -1;
  std::vector<MultiviewCameraResult> cameras;
  std::vector<double> frames;           // reference-camera frame of each point
  std::vector<double> times_s;          // the same on the reference camera's clock, (frame - 1) / fps
  std::vector<Eigen::Vector3d> points;  // trajectory knots
  bool metric = false;                  // in the surveyed frame (metres)
  std::vector<int> survey_rows;         // per camera, the surveyed row used for it (when metric)
  double reprojection_rms_px = NAN;     // all detections in the final adjustment
  int observations = 0;
};

// Throws Error when fewer than two cameras can be synced and posed, when the reference camera's
// reprojection RMS exceeds max_camera_rms_px after the adjustment (naming every camera's), or
// when the solution is degenerate (min_explained, two cameras at one place).
MultiviewResult reconstruct_multiview(const std::vector<MultiviewView>& views, const MultiviewOptions& o = {});

}  // namespace skyfix
