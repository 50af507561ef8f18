#include "skyfix/estimators/fgm/fgm.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <random>

#include "skyfix/estimators/geometry/robust_fit.h"

namespace skyfix {
namespace {

struct Synthetic {
  std::vector<cv::Point2f> q, t;
  std::vector<unsigned char> truth;  // 1 = inlier
  cv::Matx33d H;
};

// Features spread over a 640x480 query; inliers map through a rotated, scaled, mildly
// perspective homography with 0.5 px noise; outliers land anywhere in an 800x600 train image.
Synthetic make(double outlier_rate, unsigned seed, int n = 800) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> ux(0, 640), uy(0, 480), ox(0, 800), oy(0, 600), u01(0, 1);
  std::normal_distribution<float> noise(0, 0.5f);
  const double a = 37 * M_PI / 180, s = 1.3;
  Synthetic out;
  out.H = cv::Matx33d(s * std::cos(a), -s * std::sin(a), 300, s * std::sin(a), s * std::cos(a), -80, 2e-5, -1e-5, 1);
  for (int i = 0; i < n; ++i) {
    const cv::Point2f q(ux(rng), uy(rng));
    const bool inlier = u01(rng) >= outlier_rate;
    cv::Point2f t;
    if (inlier) {
      const cv::Vec3d p = out.H * cv::Vec3d(q.x, q.y, 1);
      t = cv::Point2f(static_cast<float>(p[0] / p[2]) + noise(rng), static_cast<float>(p[1] / p[2]) + noise(rng));
    } else {
      t = cv::Point2f(ox(rng), oy(rng));
    }
    out.q.push_back(q);
    out.t.push_back(t);
    out.truth.push_back(inlier ? 1 : 0);
  }
  return out;
}

struct Ratio {
  double before, after, recall;
  int kept;
};
Ratio evaluate(const Synthetic& s, const std::vector<unsigned char>& keep) {
  int in = 0, kept = 0, kept_in = 0;
  for (std::size_t i = 0; i < keep.size(); ++i) {
    in += s.truth[i];
    kept += keep[i];
    kept_in += keep[i] && s.truth[i];
  }
  return {double(in) / keep.size(), kept ? double(kept_in) / kept : 0, in ? double(kept_in) / in : 0, kept};
}

}  // namespace

TEST(Fgm, RaisesTheInlierRatioFromFiftyToNinetyPercentOutliers) {
  for (double rate : {0.5, 0.7, 0.8, 0.9}) {
    for (unsigned seed : {1u, 2u, 3u}) {
      const Synthetic s = make(rate, seed);
      const Ratio r = evaluate(s, fgm_filter(s.q, s.t, FgmOptions{}));
      std::printf("outliers %.0f%% seed %u: inlier ratio %.3f -> %.3f (kept %d, inlier recall %.3f)\n", rate * 100,
                  seed, r.before, r.after, r.kept, r.recall);
      EXPECT_GT(r.after, r.before) << rate;
      // Recall is the price of precision: measured >= 0.87 up to 80% outliers, 0.18-0.58 at 90%
      // (docs/results.md). Guard the range where most inliers must survive.
      if (rate <= 0.8) {
        EXPECT_GT(r.recall, 0.8) << "most inliers survive, " << rate;
      }
    }
  }
}

TEST(Fgm, WorksInsteadOfRansacAndBeforeIt) {
  for (double rate : {0.5, 0.7, 0.9}) {
    const Synthetic s = make(rate, 7);
    const auto keep = fgm_filter(s.q, s.t, FgmOptions{});
    std::vector<cv::Point2f> a, b;
    for (std::size_t i = 0; i < keep.size(); ++i)
      if (keep[i]) a.push_back(s.q[i]), b.push_back(s.t[i]);
    ASSERT_GE(a.size(), 8u);
    auto max_error = [&](const cv::Matx33d& H) {
      double err = 0;
      for (float x : {50.f, 320.f, 600.f})
        for (float y : {40.f, 240.f, 440.f}) {
          const cv::Vec3d p = s.H * cv::Vec3d(x, y, 1);
          err = std::max(err, transfer_error(H, {x, y}, {float(p[0] / p[2]), float(p[1] / p[2])}));
        }
      return err;
    };
    // Instead of RANSAC: FGM, then least median of squares (no threshold, no consensus).
    RobustFitOptions lmeds;
    lmeds.method = "lmeds";
    const FitResult instead = robust_fit(a, b, lmeds);
    // Before RANSAC: RANSAC on what FGM kept.
    RobustFitOptions ransac;
    ransac.method = "ransac";
    const FitResult before = robust_fit(a, b, ransac);
    ASSERT_TRUE(before.ok);
    std::printf("outliers %.0f%%: FGM + LMedS max error %.2f px; FGM + RANSAC %.2f px\n", rate * 100,
                instead.ok ? max_error(instead.H) : -1.0, max_error(before.H));
    EXPECT_LT(max_error(before.H), 2.0) << rate;
    if (rate <= 0.7) {
      ASSERT_TRUE(instead.ok);
      EXPECT_LT(max_error(instead.H), 2.0) << "FGM + LMedS, no RANSAC, up to 70% outliers";
    }
  }
}

}  // namespace skyfix
