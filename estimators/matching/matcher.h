// Descriptor matching: brute force (L2 or Hamming) or FLANN (KD-trees for float descriptors,
// LSH for binary ones), with Lowe's ratio test and an optional mutual (cross) check.
//
//   MatcherOptions o;   // brute force, ratio 0.8, mutual
//   std::vector<cv::DMatch> m = match_features(query, train, o);
#pragma once

#include <opencv2/core.hpp>

#include <vector>

#include "skyfix/core/msg/vision.h"
#include "skyfix/core/params/params.h"

namespace skyfix {

struct MatcherOptions {
  std::string method = "bf";
  double ratio = 0.8;
  bool mutual = true;
  int flann_trees = 4;
  int flann_checks = 64;
  static void declare(Schema<MatcherOptions>& s);
};

// queryIdx into query.keypoints, trainIdx into train.keypoints, distance = descriptor distance.
// Throws Error when the two sets come from different extractors.
std::vector<cv::DMatch> match_features(const msg::Features& query, const msg::Features& train, const MatcherOptions& o);

// The closest match of each train feature (ties: the first), in train-index order. A loose
// ratio test lets many query features pick the same look-alike; this keeps one.
std::vector<cv::DMatch> best_match_per_train(const std::vector<cv::DMatch>& matches, std::size_t n_train);

// The pixel positions of matched pairs: from = query keypoints, to = train keypoints.
std::pair<std::vector<cv::Point2f>, std::vector<cv::Point2f>> matched_points(const msg::Features& query,
                                                                             const msg::Features& train,
                                                                             const std::vector<cv::DMatch>& matches);

// Guided matching: for each query keypoint, the nearest descriptor among the train keypoints
// within `radius_px` of where the model H (query -> train pixels) puts it is kept when it
// beats, by `ratio`, every other train keypoint within 3 x radius_px (a local ratio test, so
// a lone candidate near a wrong prediction does not win by default). Each train keypoint is
// used once (best distance).
// With a good model this finds the correspondences a global ratio test rejects because of
// look-alikes elsewhere in the image.
std::vector<cv::DMatch> guided_matches(const msg::Features& query, const msg::Features& train, const cv::Matx33d& H,
                                       double radius_px, double ratio);

}  // namespace skyfix
