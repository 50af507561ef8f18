// Similarity models from single matches: the model recovered where a handful of right matches
// hide among hundreds of wrong ones, and the keypoint angle conventions of the extractors.
#include "skyfix/estimators/geometry/single_match_fit.h"

#include <gtest/gtest.h>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <random>

namespace skyfix {
namespace {

struct Matches {
  std::vector<cv::Point2f> from, to;
  std::vector<double> rot, log_scale;
  std::vector<int> right;  // indices of the matches the truth explains
};

// `wrong` random matches over a 800 x 600 frame and a 1024 x 1024 map, and `n_right` that
// follow the similarity (scale, rotation, translation) with 1 px of noise and keypoint
// orientations and sizes good to 8 degrees and 10 %.
Matches make_matches(std::mt19937& rng, int n_right, int wrong, double scale, double rot_rad, cv::Point2d t) {
  std::uniform_real_distribution<double> fx(0, 800), fy(0, 600), mx(0, 1024), ang(-M_PI, M_PI), ls(-1.5, 1.5);
  std::normal_distribution<double> px(0, 1), da(0, 8 * M_PI / 180), ds(0, 0.1);
  Matches m;
  for (int i = 0; i < n_right + wrong; ++i) {
    const cv::Point2f p(static_cast<float>(fx(rng)), static_cast<float>(fy(rng)));
    m.from.push_back(p);
    if (i < n_right) {
      const double c = scale * std::cos(rot_rad), s = scale * std::sin(rot_rad);
      m.to.emplace_back(static_cast<float>(c * p.x - s * p.y + t.x + px(rng)),
                        static_cast<float>(s * p.x + c * p.y + t.y + px(rng)));
      m.rot.push_back(rot_rad + da(rng));
      m.log_scale.push_back(std::log(scale) + ds(rng));
      m.right.push_back(i);
    } else {
      m.to.emplace_back(static_cast<float>(mx(rng)), static_cast<float>(mx(rng)));
      m.rot.push_back(ang(rng));
      m.log_scale.push_back(ls(rng));
    }
  }
  return m;
}

TEST(SingleMatchFit, FindsTheModelOfTenRightMatchesAmongAThousandWrongOnes) {
  std::mt19937 rng(7);
  const double scale = 1.1, rot = 0.6;
  const cv::Point2d t(120, -40);
  const Matches m = make_matches(rng, 10, 1000, scale, rot, t);
  const FitResult r = fit_similarity_from_single_matches(m.from, m.to, m.rot, m.log_scale, {});
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.method_used, "single_match");
  int right_in = 0;
  for (int i : m.right) right_in += r.inliers[i];
  EXPECT_GE(right_in, 9);
  EXPECT_LE(r.n_inliers, right_in + 2);  // a wrong match falls within 4 px of the model rarely
  EXPECT_NEAR(std::hypot(r.H(0, 0), r.H(1, 0)), scale, 0.01);
  EXPECT_NEAR(std::atan2(r.H(1, 0), r.H(0, 0)), rot, 0.01);
  // The model at the frame centre, to about a pixel.
  const cv::Point2f c(400, 300);
  const double cx = scale * (std::cos(rot) * c.x - std::sin(rot) * c.y) + t.x;
  const double cy = scale * (std::sin(rot) * c.x + std::cos(rot) * c.y) + t.y;
  EXPECT_NEAR(r.H(0, 0) * c.x + r.H(0, 1) * c.y + r.H(0, 2), cx, 1.5);
  EXPECT_NEAR(r.H(1, 0) * c.x + r.H(1, 1) * c.y + r.H(1, 2), cy, 1.5);
}

TEST(SingleMatchFit, RandomMatchesGiveNoModelOfConsequence) {
  std::mt19937 rng(3);
  const Matches m = make_matches(rng, 0, 1000, 1, 0, {0, 0});
  const FitResult r = fit_similarity_from_single_matches(m.from, m.to, m.rot, m.log_scale, {});
  EXPECT_LE(r.n_inliers, 4);
}

TEST(SingleMatchFit, MatchesWhoseKeypointsDisagreeDoNotMakeAModel) {
  // The same ten right positions, but each keypoint's orientation says another rotation: no
  // hypothesis gathers the others, as none agrees with its seed.
  std::mt19937 rng(5);
  Matches m = make_matches(rng, 10, 0, 1.0, 0.3, {10, 10});
  for (std::size_t i = 0; i < m.rot.size(); ++i) m.rot[i] = 0.3 + (i + 1) * 2 * M_PI / 11;
  const FitResult r = fit_similarity_from_single_matches(m.from, m.to, m.rot, m.log_scale, {});
  EXPECT_FALSE(r.ok);
}

// A textured image and its copy rotated by `deg` (OpenCV's sense: counter-clockwise on screen)
// and scaled by 1.2: the median rotation the keypoint angles imply (keypoint_motion), against
// the rotation of the warp in image axes.
double implied_minus_true_deg(const cv::Ptr<cv::Feature2D>& det, const std::string& extractor, double deg) {
  cv::Mat noise(480, 480, CV_8U);
  cv::RNG rng(11);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 3);
  cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
  const cv::Mat M = cv::getRotationMatrix2D(cv::Point2f(240, 240), deg, 1.2);
  cv::Mat rotated;
  cv::warpAffine(noise, rotated, M, noise.size());
  std::vector<cv::KeyPoint> ka, kb;
  cv::Mat da, db;
  det->detectAndCompute(noise, cv::noArray(), ka, da);
  det->detectAndCompute(rotated, cv::noArray(), kb, db);
  cv::BFMatcher bf(da.type() == CV_8U ? cv::NORM_HAMMING : cv::NORM_L2, true);
  std::vector<cv::DMatch> m;
  bf.match(da, db, m);
  const double truth = std::atan2(M.at<double>(1, 0), M.at<double>(0, 0));
  EXPECT_TRUE(keypoint_angles_known(extractor));
  std::vector<double> err;
  for (const auto& d : m) {
    const cv::Point2f& p = ka[d.queryIdx].pt;
    const cv::Point2d q(M.at<double>(0, 0) * p.x + M.at<double>(0, 1) * p.y + M.at<double>(0, 2),
                        M.at<double>(1, 0) * p.x + M.at<double>(1, 1) * p.y + M.at<double>(1, 2));
    if (std::hypot(q.x - kb[d.trainIdx].pt.x, q.y - kb[d.trainIdx].pt.y) > 3) continue;  // a wrong match
    const double implied = keypoint_motion(ka[d.queryIdx], kb[d.trainIdx]).first;
    err.push_back(std::remainder(implied - truth, 2 * M_PI) * 180 / M_PI);
  }
  EXPECT_GE(err.size(), 20u) << extractor;
  if (err.empty()) return 180;
  std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
  return err[err.size() / 2];
}

TEST(SingleMatchFit, KeypointAnglesAreTheImageRotationForEachExtractor) {
  for (double deg : {35.0, -70.0}) {
    EXPECT_NEAR(implied_minus_true_deg(cv::SIFT::create(1000), "sift", deg), 0, 5) << deg;
    EXPECT_NEAR(implied_minus_true_deg(cv::ORB::create(1000), "orb", deg), 0, 5) << deg;
    EXPECT_NEAR(implied_minus_true_deg(cv::AKAZE::create(), "akaze", deg), 0, 5) << deg;
  }
  EXPECT_TRUE(keypoint_angles_known("sift-root"));
  EXPECT_FALSE(keypoint_angles_known("my_learned_features"));
}

}  // namespace
}  // namespace skyfix
