#include "skyfix/estimators/features/extractor.h"

#include <gtest/gtest.h>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "skyfix/estimators/geometry/robust_fit.h"
#include "skyfix/estimators/matching/matcher.h"
#include "skyfix/sensors/sim/world.h"

namespace skyfix {
namespace {
cv::Mat texture() {
  sim::WorldOptions w;
  w.size_px = 640;
  w.gsd_m = 0.25;
  return sim::generate_world(w).image()(cv::Rect(0, 80, 640, 480)).clone();
}
}  // namespace

TEST(Features, EveryKindFindsSpreadFeaturesWithDescriptors) {
  const cv::Mat img = texture();
  for (const char* kind : {"sift", "orb", "akaze"}) {
    SCOPED_TRACE(kind);
    FeatureOptions o;
    o.kind = kind;
    o.n_features = 500;
    const msg::Features f = FeatureExtractor(o).extract(img);
    EXPECT_GT(f.keypoints.size(), 200u);
    EXPECT_LE(f.keypoints.size(), 500u);
    EXPECT_EQ(f.descriptors.rows, static_cast<int>(f.keypoints.size()));
    // Even spread: every cell of the 4x3 grid holds features.
    std::vector<int> cells(12, 0);
    for (const auto& k : f.keypoints) ++cells[std::min(2, int(k.pt.y * 3 / 480)) * 4 + std::min(3, int(k.pt.x * 4 / 640))];
    for (int c : cells) EXPECT_GT(c, 0);
  }
}

TEST(Features, BlackBordersAreMaskedAndRootSiftIsNormalised) {
  cv::Mat img = texture();
  cv::Mat rotated;
  cv::warpAffine(img, rotated, cv::getRotationMatrix2D({320, 240}, 30, 1.0), img.size());  // black corners
  FeatureOptions o;
  o.rootsift = true;
  const msg::Features f = FeatureExtractor(o).extract(rotated);
  cv::Mat gray;
  cv::cvtColor(rotated, gray, cv::COLOR_BGR2GRAY);
  for (const auto& k : f.keypoints) {
    const cv::Rect around(int(k.pt.x) - 5, int(k.pt.y) - 5, 11, 11);
    double lo;
    cv::minMaxLoc(gray(around & cv::Rect(0, 0, 640, 480)), &lo);
    EXPECT_GT(lo, 8) << "a feature on the black border's edge at " << k.pt;
  }
  EXPECT_EQ(f.extractor, "sift-root");
  for (int r = 0; r < std::min(20, f.descriptors.rows); ++r) {
    const cv::Mat row = f.descriptors.row(r);
    EXPECT_NEAR(row.dot(row), 1.0, 1e-4) << "RootSIFT rows have unit L2 norm";
  }
}

TEST(Features, MatchingAndRansacRecoverAKnownRotation) {
  const cv::Mat img = texture();
  const cv::Matx23d A = cv::getRotationMatrix2D({320, 240}, 25, 0.9);
  cv::Mat warped;
  cv::warpAffine(img, warped, A, img.size());
  for (const char* kind : {"sift", "orb", "akaze"})
    for (const char* method : {"bf", "flann"}) {
      SCOPED_TRACE(std::string(kind) + "/" + method);
      FeatureOptions fo;
      fo.kind = kind;
      FeatureExtractor ex(fo);
      const msg::Features a = ex.extract(img), b = ex.extract(warped);
      MatcherOptions mo;
      mo.method = method;
      const auto m = match_features(a, b, mo);
      std::vector<cv::Point2f> p, q;
      for (const auto& d : m) p.push_back(a.keypoints[d.queryIdx].pt), q.push_back(b.keypoints[d.trainIdx].pt);
      RobustFitOptions ro;
      ro.model = "similarity";
      const FitResult r = robust_fit(p, q, ro);
      ASSERT_TRUE(r.ok);
      EXPECT_GT(r.n_inliers, 50);
      const cv::Matx33d H(A(0, 0), A(0, 1), A(0, 2), A(1, 0), A(1, 1), A(1, 2), 0, 0, 1);
      for (const cv::Point2f x : {cv::Point2f(100, 100), cv::Point2f(500, 400)}) {
        const cv::Vec3d e = H * cv::Vec3d(x.x, x.y, 1);
        EXPECT_LT(transfer_error(r.H, x, {float(e[0]), float(e[1])}), 1.5);
      }
    }
}

// The brute-force matcher's matrix-product search finds BFMatcher's matches: exactly for
// SIFT (whole numbers), to float rounding for RootSIFT; with the ratio test and mutually.
TEST(Features, BruteForceMatchesAreBFMatchersOwn) {
  sim::WorldOptions wo;
  wo.size_px = 1024;
  const cv::Mat world = sim::generate_world(wo).image();
  for (const bool root : {false, true}) {
    FeatureOptions fo;
    fo.n_features = 700;
    fo.rootsift = root;
    const FeatureExtractor ex(fo);
    const msg::Features a = ex.extract(world(cv::Rect(0, 0, 512, 512))), b = ex.extract(world(cv::Rect(100, 80, 512, 512)));
    for (const bool mutual : {false, true}) {
      MatcherOptions o;
      o.ratio = 0.9;
      o.mutual = mutual;
      const auto ours = match_features(a, b, o);
      // BFMatcher's, with the same ratio test and mutual check.
      std::vector<std::vector<cv::DMatch>> knn, back;
      cv::BFMatcher(cv::NORM_L2).knnMatch(a.descriptors, b.descriptors, knn, 2);
      cv::BFMatcher(cv::NORM_L2).knnMatch(b.descriptors, a.descriptors, back, 1);
      std::vector<cv::DMatch> theirs;
      for (const auto& k : knn)
        if (k.size() == 2 && k[0].distance < o.ratio * k[1].distance &&
            (!mutual || back[k[0].trainIdx][0].trainIdx == k[0].queryIdx))
          theirs.push_back(k[0]);
      ASSERT_GT(theirs.size(), 100u);
      std::size_t same = 0;
      for (std::size_t i = 0, j = 0; i < ours.size() && j < theirs.size();) {
        if (ours[i].queryIdx < theirs[j].queryIdx) ++i;
        else if (ours[i].queryIdx > theirs[j].queryIdx) ++j;
        else {
          same += ours[i].trainIdx == theirs[j].trainIdx && std::abs(ours[i].distance - theirs[j].distance) < 1e-3 * (1 + theirs[j].distance);
          ++i, ++j;
        }
      }
      if (!root) {
        EXPECT_EQ(ours.size(), theirs.size()) << "mutual " << mutual;
        EXPECT_EQ(same, theirs.size()) << "mutual " << mutual;
      } else {  // float rounding may flip a ratio test at its edge
        EXPECT_NEAR(double(ours.size()), double(theirs.size()), 0.02 * theirs.size()) << "mutual " << mutual;
        EXPECT_GE(same, 0.98 * theirs.size()) << "mutual " << mutual;
      }
    }
  }
}

TEST(Features, MatchingRefusesToMixExtractors) {
  msg::Features a, b;
  a.extractor = "sift";
  b.extractor = "orb";
  EXPECT_THROW(match_features(a, b, MatcherOptions{}), Error);
}

}  // namespace skyfix
