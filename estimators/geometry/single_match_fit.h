// Similarity models hypothesised from single matches: each match of two oriented, scaled
// keypoints (SIFT, ORB, AKAZE) implies a whole similarity by itself, from the ratio of their
// sizes, the difference of their orientations and their positions. Every match is tried as a
// hypothesis, so the search is exhaustive and deterministic, and it finds a model among
// thousands of matches of which a handful are right, where a two-point RANSAC's samples rarely
// hold two right ones. (Lowe, "Distinctive image features from scale-invariant keypoints",
// IJCV 60(2), 2004, section 7.3: clustering in pose space; Philbin et al., "Object retrieval
// with large vocabularies and fast spatial matching", CVPR 2007: single-correspondence
// hypotheses with local optimisation.)
//
//   std::vector<double> rot, log_scale;   // per match: map - frame orientation, log size ratio
//   FitResult r = fit_similarity_from_single_matches(from_px, to_px, rot, log_scale, {});
//
// For each hypothesis, the matches it explains are those whose own orientation and scale
// agree with it (within angle_tolerance_deg and a factor scale_tolerance) and whose position
// it predicts within threshold_px plus seed_radius_frac of their distance from the seed (a
// keypoint's orientation and scale are known to a few degrees and percent, so its model is
// loose away from it). A least-squares similarity through them is then refined by position
// alone at 4, 2 and 1 x threshold_px (local optimisation); the hypothesis with the most
// matches within threshold_px wins. Its inliers are those, by position alone.
//
// O(n^2) in the matches, each pair first tested on orientation and scale (cheap). The result's
// method_used is "single_match".
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <utility>
#include <vector>

#include "skyfix/estimators/geometry/robust_fit.h"

namespace skyfix {

struct SingleMatchFitOptions {
  double threshold_px = 4;          // inlier distance of the final model
  double angle_tolerance_deg = 30;  // a match agrees with a hypothesis within this rotation
  double scale_tolerance = 1.5;     // ... and within this factor of its scale
  double seed_radius_frac = 0.25;   // allowed error of a single match's model per px from its seed
  int min_consensus = 3;            // a hypothesis agreeing with fewer matches is dropped
};

// from/to: the matched points; rotation_rad[i]: the rotation from `from` to `to` match i's
// keypoints imply (image axes, y down); log_scale[i]: log(to size / from size). ok is false
// when no hypothesis reaches min_consensus.
FitResult fit_similarity_from_single_matches(const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& to,
                                             const std::vector<double>& rotation_rad,
                                             const std::vector<double>& log_scale, const SingleMatchFitOptions& o);

// The rotation (radians, image axes) and log scale (log(to size / from size)) that a match of
// keypoints `from` -> `to` implies, by the convention keypoint_angles_known() states; NaN where
// a keypoint has no angle (< 0) or no size.
std::pair<double, double> keypoint_motion(const cv::KeyPoint& from, const cv::KeyPoint& to);

// Whether match i's keypoints agree with model H (any homography) where it puts from[i]: their
// rotation within angle_tolerance_deg and their scale within scale_tolerance of H's local ones.
bool keypoints_agree(const cv::Matx33d& H, const cv::Point2f& from, double rotation_rad, double log_scale,
                     const SingleMatchFitOptions& o);

// Whether an extractor's keypoint angles (degrees) are the direction in image axes (y down),
// so that a match's rotation is (angle_to - angle_from) in degrees: OpenCV's SIFT, ORB and
// AKAZE (test KeypointAnglesAreTheImageRotationForEachExtractor). False for an extractor not
// known to do so, whose keypoints then imply no model.
bool keypoint_angles_known(const std::string& extractor);

}  // namespace skyfix
