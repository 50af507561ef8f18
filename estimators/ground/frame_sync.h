// When frame i of one camera is frame j of another, from what both saw: j = alpha * i + beta,
// for unsynchronized cameras (consumer cameras started by hand, different frame rates) that
// watch one moving object (the drone over the ground cameras).
//
//   FrameTrack a = make_frame_track(*cam0, first_frame0, pixels0, 59.94);
//   FrameTrack b = make_frame_track(*cam1, first_frame1, pixels1, 30.0);
//   SyncEstimate s = estimate_sync(a, b);      // s.alpha ~ 30 / 59.94, s.beta in frames of b
//
// The method (after Albl et al., "On the two-view geometry of unsynchronized cameras", and the
// search of arXiv:2003.04784): for a candidate (alpha, beta), each seen frame i of the first
// camera is paired with the second camera's detection at j = alpha i + beta, interpolated
// between its two neighbouring frames. The correct offset makes the pairs one rigid two-view
// geometry; a wrong one moves the object between the views, and a fundamental matrix
// (RANSAC, on undistorted image coordinates) explains fewer of them. The score is the number of
// inliers among a fixed, even sample of the first camera's frames (`samples`), so that a short
// overlap, which any geometry explains, cannot win:
//   1. coarse: every `coarse_step_s` over the whole overlap (or +-`max_offset_s`), at a loose
//      threshold that tolerates half a step of motion; the best `peaks` local maxima go on;
//   2. fine: each peak searched frame by frame within one coarse step, at `threshold_px`;
//   3. sub-frame: a tenth of a frame within +-1 frame, by the truncated mean Sampson error
//      (MSAC) of the geometry refitted to every pair, its minimum located by a parabola.
// alpha is the ratio of the nominal frame rates (the calibration's fps); a camera whose rate is
// not known cannot be synced. Measured: a quarter of a frame with 1 px label noise (simulated),
// within 0.7 frames on dataset 3 except the variable-rate Mate 7 (docs/results.md).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "skyfix/sensors/camera/camera_model.h"

namespace skyfix {

// One camera's detections of the object, one per frame, as pixels and as unit rays.
struct FrameTrack {
  int first_frame = 1;
  double fps = 0;                       // nominal frame rate; 0: unknown (then it cannot be synced)
  double focal_px = 1;                  // to state thresholds in pixels
  std::vector<Eigen::Vector2d> pixels;  // NaN where not seen
  std::vector<Eigen::Vector3d> rays;    // unit rays, camera frame (NaN where not seen)

  // The ray at a fractional frame, linear between the two frames around it (both seen), or
  // exactly a seen frame. False outside the track or next to a gap.
  bool ray_at(double frame, Eigen::Vector3d* ray) const;
  bool pixel_at(double frame, Eigen::Vector2d* px) const;
  int last_frame() const { return first_frame + static_cast<int>(pixels.size()) - 1; }
  std::vector<int> seen_frames() const;
};

// The point of a ray on the image plane z = 1, times f (pixels from the principal point for f
// the focal length), for a ray in front of the camera (z > 0.05); false behind or beside it.
bool image_plane_point(const Eigen::Vector3d& ray, double f, cv::Point2d* p);

FrameTrack make_frame_track(const CameraModel& camera, int first_frame, const std::vector<Eigen::Vector2d>& pixels,
                            double fps);

struct SyncOptions {
  double max_offset_s = 0;          // |offset between the cameras' starts| to search; 0: the whole overlap
  double coarse_step_s = 0.5;       // stage 1 step
  double coarse_threshold_px = 25;  // stage 1 RANSAC threshold (the motion of half a step)
  double threshold_px = 4;          // stages 2 and 3
  int samples = 600;                // frames of the first camera, evenly spread, scored at each candidate
  int min_pairs = 60;               // fewer pairs at a candidate: not scored
  int peaks = 3;                    // stage 1 maxima refined
};

struct SyncEstimate {
  bool ok = false;
  std::string why;  // when not ok
  double alpha = NAN, beta = NAN;
  int pairs = 0, inliers = 0;   // at the estimate, of the sampled pairs
  double sampson_rms_px = NAN;  // of the inliers at the estimate
};

// Sync of `b` against `a`: frame i of a is frame alpha i + beta of b.
SyncEstimate estimate_sync(const FrameTrack& a, const FrameTrack& b, const SyncOptions& o = {});

// The pairs at (alpha, beta): every seen frame of `a` and the matching ray of b, where b sees.
struct FramePairs {
  std::vector<double> frames_a;
  std::vector<Eigen::Vector3d> rays_a, rays_b;
};
FramePairs frame_pairs(const FrameTrack& a, const FrameTrack& b, double alpha, double beta);

}  // namespace skyfix
