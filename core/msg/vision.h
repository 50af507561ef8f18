// Vision messages: features with descriptors, matches between two feature sets, homographies.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "skyfix/core/msg/csv_cells.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/message.h"

namespace skyfix::msg {

struct Features {
  std::vector<cv::KeyPoint> keypoints;  // pixel coordinates of the source image (x right, y down)
  cv::Mat descriptors;                  // one row per keypoint: CV_32F (SIFT-like) or CV_8U (binary)
  std::string extractor;                // "sift", "orb", ... (matchers refuse to mix kinds)
  cv::Size image_size;
  Image image;                          // the frame they came from (shared pixels, for drawing)
  // Octave pyramid (when the frame asked for it, Image::scale_levels): the same frame at
  // `scale` = 1/2, 1/4, ... of its size, keypoints in that level's pixels. Empty otherwise.
  double scale = 1;                     // this set's pixels per frame pixel
  std::vector<Features> levels;
};

struct Matches {
  std::vector<cv::DMatch> matches;  // queryIdx into `query`, trainIdx into `train`
  Features query, train;            // shared: no descriptor copies
  std::vector<unsigned char> inlier_mask;  // empty until an outlier filter ran; 1 = kept
};

struct Homography {
  cv::Matx33d H = cv::Matx33d::eye();  // maps `from` pixels to `to` pixels
  int inliers = 0, matches = 0;
  bool valid = false;
};

}  // namespace skyfix::msg

namespace skyfix {

template <>
struct MessageTraits<msg::Features> {
  static constexpr const char* kName = "Features";
  static constexpr const char* kDoc = "keypoints with descriptors from one image";
  static constexpr const char* kCsvText = "extractor";
  static void csv_header(std::vector<std::string>& c) { c.insert(c.end(), {"extractor", "count"}); }
  // "annotations": foxglove.ImageAnnotations, the keypoints over their frame (image panel).
  static void foxglove(const msg::Features& m, Timestamp t, FoxgloveViews& v) {
    AnnotationPoints a;
    a.colors = {cv::Scalar(1, 0.85, 0, 1)};
    a.size = 3;
    for (const auto& k : m.keypoints) a.points.push_back(k.pt * (1 / m.scale));
    v.add("annotations", "foxglove.ImageAnnotations",
          foxglove_image_annotations(t, {a}, std::to_string(m.keypoints.size()) + " " + m.extractor + " keypoints"));
  }
  static void csv_row(const msg::Features& m, std::vector<std::string>& c) {
    c.push_back(m.extractor);
    push_cells(c, {double(m.keypoints.size())});
  }
};

template <>
struct MessageTraits<msg::Matches> {
  static constexpr const char* kName = "Matches";
  static constexpr const char* kDoc = "putative or filtered correspondences between two feature sets";
  static void csv_header(std::vector<std::string>& c) { c.insert(c.end(), {"matches", "inliers"}); }
  // "annotations": foxglove.ImageAnnotations over the query frame: inliers green, the others red.
  static void foxglove(const msg::Matches& m, Timestamp t, FoxgloveViews& v) {
    AnnotationPoints in, out;
    in.colors = {cv::Scalar(0.2, 1, 0.3, 1)};
    out.colors = {cv::Scalar(1, 0.2, 0.2, 0.8)};
    const double s = m.query.scale > 0 ? 1 / m.query.scale : 1;
    for (std::size_t k = 0; k < m.matches.size(); ++k) {
      const int q = m.matches[k].queryIdx;
      if (q < 0 || q >= static_cast<int>(m.query.keypoints.size())) continue;
      const bool inlier = m.inlier_mask.empty() || (k < m.inlier_mask.size() && m.inlier_mask[k]);
      (inlier ? in : out).points.push_back(m.query.keypoints[static_cast<std::size_t>(q)].pt * s);
    }
    v.add("annotations", "foxglove.ImageAnnotations",
          foxglove_image_annotations(t, {out, in},
                                     std::to_string(in.points.size()) + " of " + std::to_string(m.matches.size()) +
                                         " matches kept"));
  }
  static void csv_row(const msg::Matches& m, std::vector<std::string>& c) {
    double inl = 0;
    for (auto v : m.inlier_mask) inl += v ? 1 : 0;
    push_cells(c, {double(m.matches.size()), m.inlier_mask.empty() ? double(m.matches.size()) : inl});
  }
};

template <>
struct MessageTraits<msg::Homography> {
  static constexpr const char* kName = "Homography";
  static constexpr const char* kDoc = "a 3x3 plane-to-plane mapping with its inlier support";
  static void csv_header(std::vector<std::string>& c) {
    c.insert(c.end(), {"valid", "inliers", "matches", "h00", "h01", "h02", "h10", "h11", "h12", "h20", "h21", "h22"});
  }
  static void csv_row(const msg::Homography& m, std::vector<std::string>& c) {
    push_cells(c, {double(m.valid), double(m.inliers), double(m.matches)});
    for (int i = 0; i < 9; ++i) c.push_back(format_number(m.H.val[i]));
  }
};

}  // namespace skyfix
