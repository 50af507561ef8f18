#include "skyfix/estimators/features/extractor.h"

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <numeric>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/camera/gray_image.h"

namespace skyfix {

void FeatureOptions::declare(Schema<FeatureOptions>& s) {
  s.param("kind", &FeatureOptions::kind).choices({"sift", "orb", "akaze"}).doc("detector and descriptor");
  s.param("n_features", &FeatureOptions::n_features).range(10, 100000).doc("features kept per image");
  s.param("rootsift", &FeatureOptions::rootsift).doc("SIFT only: RootSIFT descriptors (L1 + square root)");
  s.param("sift_contrast_threshold", &FeatureOptions::sift_contrast_threshold)
      .range(0, 1)
      .doc("SIFT: DoG contrast threshold (lower finds more features in flat imagery)");
  s.param("sift_min_contrast_threshold", &FeatureOptions::sift_min_contrast_threshold)
      .range(0, 1)
      .doc("SIFT: an image with fewer than a quarter of n_features is searched again at half the threshold, down "
           "to this (0.04, the default: never)");
  s.param("sift_edge_threshold", &FeatureOptions::sift_edge_threshold).range(1, 100).doc("SIFT: edge rejection");
  s.param("orb_fast_threshold", &FeatureOptions::orb_fast_threshold).range(1, 255).doc("ORB: FAST threshold");
  s.param("akaze_threshold", &FeatureOptions::akaze_threshold).range(1e-6, 1).doc("AKAZE: detector response threshold");
  s.param("grid_cols", &FeatureOptions::grid_cols).range(1, 64).doc("even spread: grid columns (1x1: no spreading)");
  s.param("grid_rows", &FeatureOptions::grid_rows).range(1, 64).doc("even spread: grid rows");
  s.param("oversample", &FeatureOptions::oversample).range(1, 10).doc("candidates detected per feature kept");
  s.param("mask_black_borders", &FeatureOptions::mask_black_borders)
      .doc("ignore black borders (rotated or warped images) and features on their edge");
  s.param("black_level", &FeatureOptions::black_level).range(0, 255).doc("pixels at or below this are border");
}

FeatureExtractor::FeatureExtractor(const FeatureOptions& o) : o_(o) {
  const int candidates = static_cast<int>(o.n_features * o.oversample);
  if (o.kind == "sift") {
    detector_ = cv::SIFT::create(candidates, 3, o.sift_contrast_threshold, o.sift_edge_threshold, 1.6);
    for (double c = o.sift_contrast_threshold / 2; c >= o.sift_min_contrast_threshold * (1 - 1e-9); c /= 2)
      fallbacks_.push_back(cv::SIFT::create(candidates, 3, c, o.sift_edge_threshold, 1.6));
  } else if (o.kind == "orb") {
    detector_ = cv::ORB::create(candidates, 1.2f, 8, 31, 0, 2, cv::ORB::HARRIS_SCORE, 31, o.orb_fast_threshold);
  } else if (o.kind == "akaze") {
    detector_ = cv::AKAZE::create(cv::AKAZE::DESCRIPTOR_MLDB, 0, 3, static_cast<float>(o.akaze_threshold));
  } else {
    throw Error("unknown feature kind '" + o.kind + "' (sift, orb or akaze)");
  }
}

void drop_masked(msg::Features& f, const cv::Mat& mask) {
  if (mask.empty() || f.keypoints.empty()) return;
  // Detectors test the mask at the keypoint rounded as OpenCV's KeyPointsFilter does; SIFT's
  // are reported shifted by a quarter pixel (see extract()): kept when either place is usable.
  auto usable = [&](float x, float y) {
    if (x < -0.5f || y < -0.5f) return false;
    const int c = static_cast<int>(x + 0.5f), r = static_cast<int>(y + 0.5f);
    return c < mask.cols && r < mask.rows && mask.at<unsigned char>(r, c) != 0;
  };
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  for (std::size_t i = 0; i < f.keypoints.size(); ++i) {
    const auto& p = f.keypoints[i].pt;
    if (!usable(p.x, p.y) && !usable(p.x + 0.25f, p.y + 0.25f)) continue;
    kps.push_back(f.keypoints[i]);
    if (!f.descriptors.empty()) desc.push_back(f.descriptors.row(static_cast<int>(i)));
  }
  if (kps.size() == f.keypoints.size()) return;
  f.keypoints = std::move(kps);
  f.descriptors = desc.empty() ? cv::Mat(0, f.descriptors.cols, f.descriptors.type()) : desc;
}

std::string extractor_name(const FeatureOptions& o) { return o.kind + (o.kind == "sift" && o.rootsift ? "-root" : ""); }

std::vector<int> spread_evenly(const std::vector<cv::KeyPoint>& kps, cv::Size image, int cols, int rows, int n) {
  std::vector<int> order(kps.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return kps[a].response > kps[b].response; });
  if (static_cast<int>(kps.size()) <= n || cols * rows <= 1) {
    order.resize(std::min<std::size_t>(order.size(), n));
    return order;
  }
  const int quota = std::max(1, n / (cols * rows));
  std::vector<int> count(cols * rows, 0), kept, rest;
  for (int i : order) {
    const int cx = std::clamp(static_cast<int>(kps[i].pt.x * cols / image.width), 0, cols - 1);
    const int cy = std::clamp(static_cast<int>(kps[i].pt.y * rows / image.height), 0, rows - 1);
    if (count[cy * cols + cx] < quota) {
      ++count[cy * cols + cx];
      kept.push_back(i);
    } else {
      rest.push_back(i);
    }
  }
  for (std::size_t k = 0; static_cast<int>(kept.size()) < n && k < rest.size(); ++k) kept.push_back(rest[k]);
  if (static_cast<int>(kept.size()) > n) kept.resize(n);
  return kept;
}

void to_rootsift(cv::Mat& d) {
  for (int r = 0; r < d.rows; ++r) {
    float* row = d.ptr<float>(r);
    double l1 = 0;
    for (int c = 0; c < d.cols; ++c) l1 += std::abs(row[c]);
    if (l1 <= 0) continue;
    for (int c = 0; c < d.cols; ++c) row[c] = static_cast<float>(std::sqrt(std::abs(row[c]) / l1));
  }
}

msg::Features FeatureExtractor::extract(const cv::Mat& image, const cv::Mat& user_mask) const {
  if (image.empty()) throw Error("feature extraction on an empty image");
  const cv::Mat gray = gray_image(image);
  cv::Mat mask = user_mask.empty() ? cv::Mat() : user_mask.clone();
  if (o_.mask_black_borders) {
    cv::Mat valid = gray > o_.black_level;
    // Keep descriptors off the border's edge: their patches would see the black.
    cv::erode(valid, valid, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(17, 17)));
    if (cv::countNonZero(valid) < static_cast<int>(valid.total()))  // only when there is a border
      mask = mask.empty() ? valid : (mask & valid);
  }
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  detector_->detectAndCompute(gray, mask, kps, desc);
  for (std::size_t k = 0; k < fallbacks_.size() && static_cast<int>(kps.size()) < o_.n_features / 4; ++k)
    fallbacks_[k]->detectAndCompute(gray, mask, kps, desc);
  const std::vector<int> keep = spread_evenly(kps, gray.size(), o_.grid_cols, o_.grid_rows, o_.n_features);
  msg::Features f;
  f.extractor = extractor_name(o_);
  f.image_size = gray.size();
  f.keypoints.reserve(keep.size());
  f.descriptors.create(static_cast<int>(keep.size()), desc.cols, desc.type());
  // OpenCV's SIFT detects on an image upsampled 2x with pixel centres at (x + 0.5) / 2 - 0.5
  // but reports u / 2: every keypoint is 0.25 px down and right of its true place, which
  // rotation between two images turns into up to 0.7 px of error. Corrected here.
  const float shift = o_.kind == "sift" ? -0.25f : 0.0f;
  for (std::size_t i = 0; i < keep.size(); ++i) {
    f.keypoints.push_back(kps[keep[i]]);
    f.keypoints.back().pt += cv::Point2f(shift, shift);
    desc.row(keep[i]).copyTo(f.descriptors.row(static_cast<int>(i)));
  }
  if (o_.kind == "sift" && o_.rootsift) to_rootsift(f.descriptors);
  return f;
}

}  // namespace skyfix
