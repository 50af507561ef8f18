#include "skyfix/estimators/matching/matcher.h"

#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

void MatcherOptions::declare(Schema<MatcherOptions>& s) {
  s.param("method", &MatcherOptions::method)
      .choices({"bf", "flann"})
      .doc("bf: exact brute force (L2 for float descriptors, Hamming for binary); flann: approximate (KD-trees or LSH)");
  s.param("ratio", &MatcherOptions::ratio)
      .range(0.1, 1.0)
      .doc("Lowe's ratio test: keep a match when best < ratio x second best (1: no test)");
  s.param("mutual", &MatcherOptions::mutual).doc("keep only matches that are also the best in the other direction");
  s.param("flann_trees", &MatcherOptions::flann_trees).range(1, 32).doc("flann: KD-trees (float descriptors)");
  s.param("flann_checks", &MatcherOptions::flann_checks).range(1, 4096).doc("flann: leaves visited per query");
}

namespace {
cv::Ptr<cv::DescriptorMatcher> make(const cv::Mat& d, const MatcherOptions& o) {
  const bool binary = d.type() == CV_8U;
  if (o.method == "flann") {
    cv::Ptr<cv::flann::IndexParams> ip = binary ? cv::Ptr<cv::flann::IndexParams>(new cv::flann::LshIndexParams(12, 20, 2))
                                                : cv::Ptr<cv::flann::IndexParams>(new cv::flann::KDTreeIndexParams(o.flann_trees));
    return cv::makePtr<cv::FlannBasedMatcher>(ip, cv::makePtr<cv::flann::SearchParams>(o.flann_checks));
  }
  return cv::BFMatcher::create(binary ? cv::NORM_HAMMING : cv::NORM_L2);
}

std::vector<cv::DMatch> ratio_matches(const cv::Mat& q, const cv::Mat& t, const MatcherOptions& o) {
  std::vector<std::vector<cv::DMatch>> knn;
  make(q, o)->knnMatch(q, t, knn, 2);
  std::vector<cv::DMatch> out;
  for (const auto& k : knn) {
    if (k.empty()) continue;
    if (k.size() == 1 || o.ratio >= 1.0 || k[0].distance < o.ratio * k[1].distance) out.push_back(k[0]);
  }
  return out;
}
}  // namespace

std::vector<cv::DMatch> match_features(const msg::Features& q, const msg::Features& t, const MatcherOptions& o) {
  if (q.extractor != t.extractor)
    throw Error("cannot match " + q.extractor + " features against " + t.extractor + " features");
  if (q.descriptors.empty() || t.descriptors.empty() || t.descriptors.rows < 2) return {};
  std::vector<cv::DMatch> fwd = ratio_matches(q.descriptors, t.descriptors, o);
  if (!o.mutual) return fwd;
  std::vector<std::vector<cv::DMatch>> back;
  make(t.descriptors, o)->knnMatch(t.descriptors, q.descriptors, back, 1);
  std::vector<int> best_back(t.descriptors.rows, -1);
  for (const auto& b : back)
    if (!b.empty()) best_back[b[0].queryIdx] = b[0].trainIdx;
  std::vector<cv::DMatch> out;
  for (const auto& m : fwd)
    if (best_back[m.trainIdx] == m.queryIdx) out.push_back(m);
  return out;
}

}  // namespace skyfix
