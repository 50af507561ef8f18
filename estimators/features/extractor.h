// Feature extraction: SIFT (optionally RootSIFT), ORB and AKAZE behind one interface, with
// an even spatial spread and masks for black borders (rotated or cropped queries).
//
//   FeatureOptions o;                 // SIFT, 2000 features
//   FeatureExtractor sift(o);
//   msg::Features f = sift.extract(gray_or_bgr);
//
// SIFT on a feature-poor image (a small frame at the map's scale, a small map) runs again at
// half the contrast threshold, down to sift_min_contrast_threshold, while it finds fewer than a
// quarter of n_features; images rich in features pay nothing for it. Off by default.
//
// Spread: detect `oversample` x n_features candidates, then keep the strongest in each cell
// of a grid_cols x grid_rows grid (equal quota per cell, the rest by response), so texture-rich
// corners of the frame cannot take every feature.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include <functional>
#include <memory>
#include <string>

#include "skyfix/core/msg/vision.h"
#include "skyfix/core/params/params.h"

namespace skyfix {

struct FeatureOptions {
  std::string kind = "sift";
  int n_features = 2000;
  bool rootsift = false;
  double sift_contrast_threshold = 0.04;      // OpenCV's default
  double sift_min_contrast_threshold = 0.04;  // feature-poor images: SIFT again at half the threshold, down to this (0.04: off)
  double sift_edge_threshold = 10;
  int orb_fast_threshold = 20;
  double akaze_threshold = 0.001;
  int grid_cols = 4, grid_rows = 3;
  double oversample = 2.0;
  bool mask_black_borders = true;
  int black_level = 8;
  static void declare(Schema<FeatureOptions>& s);
};

class FeatureExtractor {
 public:
  explicit FeatureExtractor(const FeatureOptions& options);
  // Keypoints and descriptors of `image` (8-bit gray or BGR). `mask` (CV_8U, non-zero =
  // usable) is combined with the black-border mask when that is enabled.
  msg::Features extract(const cv::Mat& image, const cv::Mat& mask = cv::Mat()) const;
  const FeatureOptions& options() const { return o_; }

 private:
  FeatureOptions o_;
  cv::Ptr<cv::Feature2D> detector_;
  std::vector<cv::Ptr<cv::Feature2D>> fallbacks_;  // SIFT at lower contrast thresholds, for feature-poor images
};

// Any feature extractor as a function: an 8-bit image and a mask (CV_8U, non-zero = usable;
// may be empty) -> its features. FeatureStage makes these for plugin node types.
using ImageFeaturesFn = std::function<msg::Features(const cv::Mat& image, const cv::Mat& mask)>;

// Keypoints (and their descriptor rows) on mask == 0 removed; an empty mask removes none.
void drop_masked(msg::Features& f, const cv::Mat& mask);

// The Features::extractor tag of these options: the kind, "-root" for RootSIFT. Descriptors
// match only descriptors with the same tag.
std::string extractor_name(const FeatureOptions& o);

// The cells of an even spread: keeps at most `n` keypoints, `n / cells` per cell first.
std::vector<int> spread_evenly(const std::vector<cv::KeyPoint>& kps, cv::Size image, int cols, int rows, int n);

// RootSIFT (Arandjelovic & Zisserman, CVPR 2012): L1-normalise each row, then square root.
void to_rootsift(cv::Mat& descriptors);

}  // namespace skyfix
