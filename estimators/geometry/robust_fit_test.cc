// The F-test that decides whether a homography's perspective is shown by the matches or is
// noise the similarity explains as well.
#include "skyfix/estimators/geometry/robust_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

namespace skyfix {
namespace {

// Matches over a 400 x 300 frame: `truth` applied, then Gaussian noise of `sigma_px`.
void draw_matches(std::mt19937& rng, const cv::Matx33d& truth, double sigma_px, std::vector<cv::Point2f>& from,
                  std::vector<cv::Point2f>& to) {
  std::uniform_real_distribution<float> x(0, 400), y(0, 300);
  std::normal_distribution<double> noise(0, sigma_px);
  from.clear(), to.clear();
  for (int i = 0; i < 60; ++i) {
    const cv::Point2f p(x(rng), y(rng));
    const cv::Vec3d q = truth * cv::Vec3d(p.x, p.y, 1);
    from.push_back(p);
    to.emplace_back(static_cast<float>(q[0] / q[2] + noise(rng)), static_cast<float>(q[1] / q[2] + noise(rng)));
  }
}

double refinement_p(const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& to) {
  RobustFitOptions o;
  o.model = "similarity";
  o.method = "ransac";
  o.threshold_px = 4;
  const FitResult s = robust_fit(from, to, o);
  o.model = "homography";
  o.method = "usac_magsac";
  const FitResult h = robust_fit_subset(from, to, s.inliers, o);
  EXPECT_TRUE(s.ok && h.ok);
  return homography_over_similarity_p(s.H, h.H, from, to, s.inliers, h.inliers);
}

}  // namespace

// Reference values: scipy.stats.f.sf(F, d1, d2).
TEST(FTest, TailMatchesTheFDistribution) {
  // F = ((rs - rf) / d1) / (rf / d2): rf = d2, rs = d2 + d1 F.
  auto p = [](double F, int d1, int d2) { return f_test_p_value(d2 + d1 * F, d2, d1, d2); };
  EXPECT_NEAR(p(8.6, 4, 14), 0.0010123522331630253, 1e-12);
  EXPECT_NEAR(p(3.0, 4, 30), 0.033976852816521186, 1e-12);
  EXPECT_NEAR(p(20, 6, 50) / 9.326274771996235e-12, 1, 1e-9);
  EXPECT_NEAR(p(0.5, 2, 9), 0.6224311118509421, 1e-12);
  EXPECT_EQ(f_test_p_value(10, 12, 4, 20), 1) << "the fuller model fits worse";
  EXPECT_EQ(f_test_p_value(10, 0, 4, 20), 0) << "an exact fit of inexact data";
  EXPECT_THROW(f_test_p_value(10, 5, 3, 20), Error) << "odd extra parameters: no closed form here";
}

// A nadir frame (a similarity, 1 px noise, 60 matches) rarely shows a perspective at 1e-4, the
// tile matcher's refine_significance; a tilted one (its scale 5 % larger at one corner of the
// frame than at the other) always does.
TEST(FTest, TheMatchesShowARealPerspectiveAndNotNoise) {
  std::mt19937 rng(3);
  std::vector<cv::Point2f> from, to;
  const double c = std::cos(0.6), s = std::sin(0.6);
  const cv::Matx33d similarity(1.3 * c, -1.3 * s, 50, 1.3 * s, 1.3 * c, 20, 0, 0, 1);
  int shown = 0;
  for (int trial = 0; trial < 200; ++trial) {
    draw_matches(rng, similarity, 1.0, from, to);
    shown += refinement_p(from, to) < 1e-4;
  }
  std::printf("perspective shown at 1e-4 in %d of 200 nadir frames\n", shown);
  EXPECT_LE(shown, 1) << "of 200 nadir frames (0.02 expected)";
  const cv::Matx33d tilted = similarity * cv::Matx33d(1, 0, 0, 0, 1, 0, 1e-4, 5e-5, 1);
  for (int trial = 0; trial < 20; ++trial) {
    draw_matches(rng, tilted, 1.0, from, to);
    EXPECT_LT(refinement_p(from, to), 1e-4) << trial;
  }
}

}  // namespace skyfix
