// A contrario model validation: how many false alarms would a model this good be expected to
// produce by chance? (Moisan & Stival, "A probabilistic criterion to detect rigid point
// matches between two images and estimate the fundamental matrix", IJCV 57(3), 2004, eq. 8;
// Moisan, Moulon & Monasse, "Automatic homographic registration of a pair of images, with a
// contrario elimination of outliers", IPOL 2012, eq. 2, the form OpenMVG's AC-RANSAC uses.)
//
//   std::vector<double> e = residuals_px;  // transfer error of every tentative match under H
//   AContrarioResult r = a_contrario_nfa(e, 4, 1, tile_w * tile_h, n_tiles_tested);
//   if (r.log10_nfa < std::log10(1e-3)) ... the model is meaningful
//
// Background model: under the null hypothesis (the model is wrong, the matches are random),
// a match lands in the target image uniformly, so the probability that it falls within e of
// where the model puts it is alpha(e) = pi e^2 / A (A: the target image's area, pixels^2).
// For the k best of n matches with the k-th residual e_k, and a model fitted from s points
// (N_out models per sample):
//   NFA(k) = N_tests * N_out * (n - s) * C(n, k) * C(k, s) * alpha(e_k)^(k - s)
// The result is the minimum over k > s.
//
// Matched features are not uniform: many frame features match the few most generic map
// features, and a collapsed model that maps the frame onto such a cluster explains them all.
// With `targets` (the tentative matches' target points) and `predicted` (where the model puts
// each match's source point), the background is also read from the data: the chance that a
// random match lands within e of prediction i is at least the share of the other tentative
// targets that lie within e of it, and alpha(e_k) is the mean of that over the k best matches.
//
// A model fixed before the matches were drawn (guided matching draws each match near where a
// model already found puts its feature) is judged by the binomial tail instead:
//   NFA(k) = N_tests * n * P[Binomial(n, alpha(e_k)) >= k]
// (n: the number of k tried), as nothing of those matches went into the model. The tail is
// taken as its Chernoff-Hoeffding bound exp(-n KL(k/n || alpha)): never below the true tail.
//
// N_tests counts the hypotheses tried for one frame
// (tiles verified, pyramid levels), so the bound holds per frame: NFA <= eps means fewer than
// eps false fixes are expected per frame of random matches.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace skyfix {

struct AContrarioResult {
  double log10_nfa = 0;  // log10 of the smallest NFA (0 = one false alarm: not meaningful)
  int k = 0;             // inliers at that minimum
  double threshold_px = 0;  // residual of the k-th best match
};

// residuals: one per tentative match (NaN or Inf: never an inlier). Returns log10_nfa = +inf
// when there are no more matches than s.
AContrarioResult a_contrario_nfa(std::vector<double> residuals_px, int sample_size, int models_per_sample,
                                 double target_area_px2, double tests);
// The same, with the data-driven background (targets[i] and predicted[i] per match).
// sample_size = 0: the model is fixed (the binomial-tail form above). The search over k stops
// once the NFA is below 10^floor_log10 (that value is then an upper bound): a verdict needs
// the NFA only down to well below the threshold, and strong fixes would cost O(n^2) more.
// `counted` (empty: all): the matches that count, n being their number; the others' targets
// still estimate the background (a choice made from the source points alone, such as the
// part of the frame the model puts on the map, keeps the test exact under the null).
// `agree_probability` (1: none): the chance, under the null hypothesis, that a match also
// agrees with the model in something independent of where it lands (its keypoints' orientation
// and scale); the caller gives the matches that do not agree an infinite residual, and every
// alpha is multiplied by it.
AContrarioResult a_contrario_nfa(const std::vector<double>& residuals_px, const std::vector<cv::Point2f>& targets,
                                 const std::vector<cv::Point2f>& predicted, int sample_size, int models_per_sample,
                                 double target_area_px2, double tests, double floor_log10 = -20,
                                 const std::vector<unsigned char>& counted = {}, double agree_probability = 1);

}  // namespace skyfix
