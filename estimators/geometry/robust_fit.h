// Robust model fitting between matched points: OpenCV's RANSAC, RHO, LMEDS and USAC variants
// (default, MAGSAC++, accurate), for similarity, affine or homography models.
//
//   RobustFitOptions o;        // homography, USAC MAGSAC++, 3 px
//   FitResult r = robust_fit(from_px, to_px, o);
//   if (r.ok) ... r.H (3x3, maps `from` to `to`), r.inliers (mask), r.n_inliers
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <vector>

#include "skyfix/core/params/params.h"

namespace skyfix {

struct RobustFitOptions {
  std::string method = "usac_magsac";
  std::string model = "homography";
  double threshold_px = 3.0;
  double confidence = 0.999;
  int max_iterations = 5000;
  int min_inliers = 8;
  static void declare(Schema<RobustFitOptions>& s);
};

struct FitResult {
  bool ok = false;
  std::string method_used;  // the estimator that ran (see robust_fit for substitutions)
  cv::Matx33d H = cv::Matx33d::eye();
  std::vector<unsigned char> inliers;  // one per input pair
  int n_inliers = 0;
};

// OpenCV 4.6 offers every method for homographies; for affine fits the USAC variants run
// through cv::UsacParams; similarity fits have only RANSAC and LMEDS, so a USAC or RHO request
// runs RANSAC there (FitResult::method_used says so).
FitResult robust_fit(const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& to, const RobustFitOptions& o);

// Fits `o` to the pairs with use[i] set (all when `use` is empty). The result's inlier mask
// covers all pairs (pairs not used are outliers).
FitResult robust_fit_subset(const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& to,
                            const std::vector<unsigned char>& use, const RobustFitOptions& o);

// Reprojection error of `to` against H * `from`, pixels.
double transfer_error(const cv::Matx33d& H, const cv::Point2f& from, const cv::Point2f& to);

// First-order covariance (pixels^2 of the `to` image) of H applied to `point`, from the
// homography's least-squares fit to the inlier pairs: the residual variance times
// (J^T J)^-1 over the 8 parameters, carried to the mapped point. Computed in normalised
// coordinates (Hartley), so it is well conditioned at any image size. NaN with < 5 inliers.
Eigen::Matrix2d mapped_point_covariance(const cv::Matx33d& H, const std::vector<cv::Point2f>& from,
                                        const std::vector<cv::Point2f>& to, const std::vector<unsigned char>& inliers,
                                        const cv::Point2d& point);

// F-test of nested least-squares models: the probability, were the simpler model true with
// Gaussian residuals, that `extra` more parameters lower the residual sum of squares from
// rss_simple to rss_full or below, the fuller model keeping `dof` residual degrees of
// freedom. `extra` must be even (the F distribution's tail then has a closed form). 1 when
// the fuller model fits no better.
double f_test_p_value(double rss_simple, double rss_full, int extra, int dof);

// That F-test for a homography (8 parameters) against the similarity (4) it refines, over the
// pairs both call inliers (two residuals each). 1 with fewer than 5 such pairs.
double homography_over_similarity_p(const cv::Matx33d& similarity, const cv::Matx33d& homography,
                                    const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& to,
                                    const std::vector<unsigned char>& similarity_inliers,
                                    const std::vector<unsigned char>& homography_inliers);

}  // namespace skyfix
