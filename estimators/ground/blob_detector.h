// A drone against the sky, seen from below: a dark (or bright) moving blob on a background
// that changes slowly. The classical detector of the ground stereo tracker, for cameras whose
// background is mostly sky (a model-based detector: dnn_detector).
//
//   BlobDetector d(BlobDetectorOptions{});
//   std::optional<Blob> b = d.detect(gray);   // every frame, in order; updates the background
//
// Background: a per-pixel running mean (rate `learning_rate`), seeded by the first frame and
// updated only where no blob is found, so a hovering drone is not absorbed; where the drone
// stood in the first frame the background heals as soon as it leaves (it is then lighter than
// the model, which a dark-blob detector does not see). Foreground: pixels darker than the
// model by `threshold` gray levels (the model's mean brightness changes are removed first:
// slow light changes and auto-exposure), opened by `open_px`, as connected components;
// the largest one between `min_area_px` and `max_area_px` wins. Its centre is the
// contrast-weighted centroid (sub-pixel); its score the mean contrast over `threshold`, at
// most 1. The first `warmup_frames` frames only build the model.
#pragma once

#include <opencv2/core.hpp>

#include <optional>

#include "skyfix/core/params/params.h"

namespace skyfix {

struct BlobDetectorOptions {
  double learning_rate = 0.05;
  double threshold = 25;  // gray levels
  bool dark = true;       // the drone is darker than the background (false: brighter, a lit drone at night)
  int min_area_px = 12, max_area_px = 40000;
  int open_px = 1;  // radius of the opening that removes noise specks (0: none)
  int warmup_frames = 3;
  template <class O>
  static void declare_fields(Schema<O>& s);
  static void declare(Schema<BlobDetectorOptions>& s) { declare_fields(s); }
};

struct Blob {
  cv::Point2d centre;
  cv::Rect box;
  int area_px = 0;
  double contrast = 0;  // mean difference from the background, gray levels
  double score = 0;     // contrast / threshold / 2, at most 1
  int candidates = 0;   // components that passed the area test
};

class BlobDetector {
 public:
  explicit BlobDetector(const BlobDetectorOptions& o = {}) : o_(o) {}
  // A gray (CV_8U) or colour image (converted to gray). Throws Error for an empty image or one
  // whose size changed.
  std::optional<Blob> detect(const cv::Mat& image);
  const cv::Mat& background() const { return model_; }  // CV_32F
  int frames() const { return frames_; }

 private:
  BlobDetectorOptions o_;
  cv::Mat model_;
  int frames_ = 0;
};

template <class O>
void BlobDetectorOptions::declare_fields(Schema<O>& s) {
  using T = BlobDetectorOptions;
  s.template param<double>("threshold", &T::threshold)
      .range(1, 255)
      .doc("gray levels the drone differs from the background model by (after the frame's mean change)");
  s.template param<bool>("dark", &T::dark).doc("the drone is darker than the sky (false: brighter, a lit drone at night)");
  s.template param<double>("learning_rate", &T::learning_rate)
      .range(1e-4, 1)
      .doc("how fast the background model follows the sky (running mean), where no drone is");
  s.template param<int>("min_area_px", &T::min_area_px).range(1, 10000000).unit("px").doc("smallest blob");
  s.template param<int>("max_area_px", &T::max_area_px).range(1, 100000000).unit("px").doc("largest blob");
  s.template param<int>("open_px", &T::open_px).range(0, 20).unit("px").doc("opening radius that removes noise specks");
  s.template param<int>("warmup_frames", &T::warmup_frames).range(0, 10000).doc("frames that only build the model");
}

}  // namespace skyfix
