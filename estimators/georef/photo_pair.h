// Two overlapping photos matched by their content: ORB features, cross-checked brute-force
// matching and a RANSAC similarity (rotation, uniform scale, shift) or homography between
// them. The yaw check (yaw_check.h) uses the similarity, the image chain (image_chain.h) the
// homography: a similarity fitted where two tilted photos overlap has that region's scale, not
// the scale at the photo centre, and chained over many photos the difference adds up.
//
//   if (auto s = photo_similarity(image_a, image_b)) ... s->b_to_a * Eigen::Vector3d(x, y, 1)
//   if (auto h = photo_homography(image_a, image_b)) ... h->b_to_a (3 x 3)
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <optional>

namespace skyfix {

struct PhotoSimilarity {
  Eigen::Matrix<double, 2, 3> b_to_a = Eigen::Matrix<double, 2, 3>::Zero();  // b's pixels -> a's (full size)
  int inliers = 0;
  double scale() const;  // a's pixels per b's pixel
};

struct PhotoHomography {
  Eigen::Matrix3d b_to_a = Eigen::Matrix3d::Identity();  // b's pixels -> a's (full size)
  int inliers = 0;
};

// Both photos are matched at most `max_side` pixels on their long side (gray). nullopt when
// they do not match: fewer than `min_inliers` RANSAC inliers (4 px at the matching size).
std::optional<PhotoSimilarity> photo_similarity(const cv::Mat& image_a, const cv::Mat& image_b, int min_inliers = 30,
                                                int max_side = 1000);
std::optional<PhotoHomography> photo_homography(const cv::Mat& image_a, const cv::Mat& image_b, int min_inliers = 30,
                                                int max_side = 1000);

}  // namespace skyfix
