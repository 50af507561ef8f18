// Several cameras' detections of one object, brought to one time. Cameras that are not
// triggered together expose at different instants: the engine's sync policy (with the node's
// sync_tolerance_s) joins each frame with the other cameras' frames up to the tolerance later,
// and this class moves every later frame's pixel back to the set's time (the earliest frame),
// linearly between that camera's previous detection and this one.
//
//   DetectionInterpolator d(2);                       // two cameras
//   auto s = d.add(t_set, {{t0, px0}, {t1, px1}});   // each camera's frame time and pixel
//   s.pixels[c]: camera c at t_set; s.interpolated: every camera was bracketed
//
// A camera whose previous detection is missing or older than max_gap_s (the first frame, after
// an occlusion) keeps its own pixel: the set's skew is then up to the tolerance, and
// `interpolated` is false. Between 30 Hz frames a drone moving at 1 m/s 1.5 m from the camera
// moves up to about 8 px (f = 360 px); a linear path between frames leaves a small fraction of
// a pixel.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "skyfix/core/params/params.h"

namespace skyfix {

struct TimedPixel {
  double t_s = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
};

struct DetectionInterpolatorOptions {
  double max_gap_s = 0.1;   // the longest time between a camera's two detections that is interpolated
  bool interpolate = true;  // false: each camera's own pixel, whatever the skew
  template <class O>
  static void declare_fields(Schema<O>& s);
  static void declare(Schema<DetectionInterpolatorOptions>& s) { declare_fields(s); }
};

struct SyncedPixels {
  std::vector<Eigen::Vector2d> pixels;
  double skew_s = 0;          // the latest frame's time after the set's
  bool interpolated = false;  // every frame later than the set's time was brought to it
};

class DetectionInterpolator {
 public:
  explicit DetectionInterpolator(int cameras, const DetectionInterpolatorOptions& o = {})
      : o_(o), last_(static_cast<std::size_t>(cameras)), have_(static_cast<std::size_t>(cameras), false) {}
  // One set: `frames[c]` is camera c's frame (time and pixel), none earlier than t_set.
  SyncedPixels add(double t_set, const std::vector<TimedPixel>& frames);

 private:
  DetectionInterpolatorOptions o_;
  std::vector<TimedPixel> last_;
  std::vector<bool> have_;
};

template <class O>
void DetectionInterpolatorOptions::declare_fields(Schema<O>& s) {
  using T = DetectionInterpolatorOptions;
  s.template param<bool>("interpolate", &T::interpolate)
      .doc("bring each later frame's pixel back to the set's time, linearly between that camera's previous "
           "detection and this one (false: each camera's own pixel, up to sync_tolerance_s apart)");
  s.template param<double>("max_gap_s", &T::max_gap_s)
      .range(1e-4, 10)
      .unit("s")
      .doc("the longest time between a camera's two detections that is interpolated across");
}

}  // namespace skyfix
