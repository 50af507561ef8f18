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

}  // namespace skyfix
