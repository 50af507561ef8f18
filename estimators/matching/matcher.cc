#include "skyfix/estimators/matching/matcher.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <Eigen/Core>
#include <Eigen/Dense>
#include <opencv2/core/hal/hal.hpp>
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

// The two nearest rows of `t` to each row of `q` by L2, exactly as a brute-force search finds
// them, through one matrix product a block of rows at a time: |q - t|^2 = |q|^2 + |t|^2 - 2 q.t
// (2-4x faster than cv::BFMatcher's distance per pair). For descriptors of whole numbers up to
// 255 (SIFT's) every product and sum is below 2^24, so the float arithmetic is exact and the
// matches are BFMatcher's; for others, the distances agree to float rounding.
std::vector<std::vector<cv::DMatch>> knn2_l2(const cv::Mat& q, const cv::Mat& t) {
  using Rows = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const cv::Mat qc = q.isContinuous() ? q : q.clone(), tc = t.isContinuous() ? t : t.clone();
  const Eigen::Map<const Rows> Q(qc.ptr<float>(), qc.rows, qc.cols), T(tc.ptr<float>(), tc.rows, tc.cols);
  const Eigen::VectorXf tn = T.rowwise().squaredNorm();
  std::vector<std::vector<cv::DMatch>> out(q.rows);
  constexpr int kBlock = 128, kChunk = 16;
  Eigen::MatrixXf dots;  // block rows x train rows
  for (int r0 = 0; r0 < Q.rows(); r0 += kBlock) {
    const int n = std::min<int>(kBlock, static_cast<int>(Q.rows()) - r0);
    // train x block, each column one query: |t|^2 - 2 q.t, the distance less the query's |q|^2.
    dots.noalias() = (-2 * T) * Q.middleRows(r0, n).transpose();
    dots.colwise() += tn;
    const int m = static_cast<int>(T.rows()), whole = m - m % kChunk;
    for (int k = 0; k < n; ++k) {
      const float qn = Q.row(r0 + k).squaredNorm();
      const float* d = dots.col(k).data();
      float b1 = INFINITY, b2 = INFINITY;
      int i1 = -1, i2 = -1;
      auto scan = [&](int from, int to) {
        for (int j = from; j < to; ++j) {
          const float e = d[j];
          if (e < b1) b2 = b1, i2 = i1, b1 = e, i1 = j;
          else if (e < b2) b2 = e, i2 = j;
        }
      };
      // A chunk whose least distance is not below the second best holds neither.
      for (int j = 0; j < whole; j += kChunk)
        if (Eigen::Map<const Eigen::Array<float, kChunk, 1>>(d + j).minCoeff() < b2) scan(j, j + kChunk);
      scan(whole, m);
      b1 += qn, b2 += qn;
      auto& m = out[r0 + k];
      if (i1 >= 0) m.emplace_back(r0 + k, i1, std::sqrt(std::max(0.f, b1)));
      if (i2 >= 0) m.emplace_back(r0 + k, i2, std::sqrt(std::max(0.f, b2)));
    }
  }
  return out;
}

std::vector<std::vector<cv::DMatch>> knn(const cv::Mat& q, const cv::Mat& t, int k, const MatcherOptions& o) {
  if (o.method == "bf" && q.type() == CV_32F && t.type() == CV_32F && k <= 2) {
    auto m = knn2_l2(q, t);
    if (k == 1)
      for (auto& v : m) v.resize(std::min<std::size_t>(1, v.size()));
    return m;
  }
  std::vector<std::vector<cv::DMatch>> m;
  make(q, o)->knnMatch(q, t, m, k);
  return m;
}

std::vector<cv::DMatch> ratio_matches(const cv::Mat& q, const cv::Mat& t, const MatcherOptions& o) {
  const std::vector<std::vector<cv::DMatch>> knn = skyfix::knn(q, t, 2, o);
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
  const std::vector<std::vector<cv::DMatch>> back = knn(t.descriptors, q.descriptors, 1, o);
  std::vector<int> best_back(t.descriptors.rows, -1);
  for (const auto& b : back)
    if (!b.empty()) best_back[b[0].queryIdx] = b[0].trainIdx;
  std::vector<cv::DMatch> out;
  for (const auto& m : fwd)
    if (best_back[m.trainIdx] == m.queryIdx) out.push_back(m);
  return out;
}

std::vector<cv::DMatch> best_match_per_train(const std::vector<cv::DMatch>& matches, std::size_t n_train) {
  std::vector<int> best(n_train, -1);
  for (int i = 0; i < static_cast<int>(matches.size()); ++i) {
    int& b = best[matches[i].trainIdx];
    if (b < 0 || matches[i].distance < matches[b].distance) b = i;
  }
  std::vector<cv::DMatch> out;
  for (int b : best)
    if (b >= 0) out.push_back(matches[b]);
  return out;
}

std::pair<std::vector<cv::Point2f>, std::vector<cv::Point2f>> matched_points(const msg::Features& q,
                                                                             const msg::Features& t,
                                                                             const std::vector<cv::DMatch>& matches) {
  std::pair<std::vector<cv::Point2f>, std::vector<cv::Point2f>> p;
  p.first.reserve(matches.size()), p.second.reserve(matches.size());
  for (const auto& m : matches) p.first.push_back(q.keypoints[m.queryIdx].pt), p.second.push_back(t.keypoints[m.trainIdx].pt);
  return p;
}

std::vector<cv::DMatch> guided_matches(const msg::Features& q, const msg::Features& t, const cv::Matx33d& H,
                                       double radius_px, double ratio) {
  if (q.extractor != t.extractor)
    throw Error("cannot match " + q.extractor + " features against " + t.extractor + " features");
  if (q.keypoints.empty() || t.keypoints.empty()) return {};
  // Descriptor distance without cv::norm's per-call overhead (this loop makes many).
  const bool binary = t.descriptors.type() == CV_8U;
  const int len = t.descriptors.cols;
  auto distance = [&](int i, int j) -> float {
    if (binary) return static_cast<float>(cv::hal::normHamming(q.descriptors.ptr<uchar>(i), t.descriptors.ptr<uchar>(j), len));
    return std::sqrt(cv::hal::normL2Sqr_(q.descriptors.ptr<float>(i), t.descriptors.ptr<float>(j), len));
  };
  // Bucket the train keypoints on a grid of radius-sized cells.
  const double cell = std::max(1.0, radius_px);
  std::unordered_map<long long, std::vector<int>> grid;
  auto key = [](long long gx, long long gy) {
    return static_cast<long long>((static_cast<unsigned long long>(gx) << 32) ^ (static_cast<unsigned long long>(gy) & 0xffffffffULL));
  };
  for (int i = 0; i < static_cast<int>(t.keypoints.size()); ++i)
    grid[key(static_cast<long long>(std::floor(t.keypoints[i].pt.x / cell)),
             static_cast<long long>(std::floor(t.keypoints[i].pt.y / cell)))]
        .push_back(i);
  std::vector<cv::DMatch> candidates;  // one per query feature, in query order
  const double r2 = radius_px * radius_px, outer2 = 9 * r2;
  std::vector<std::pair<int, float>> near;  // (train index, distance) within the outer radius
  for (int i = 0; i < static_cast<int>(q.keypoints.size()); ++i) {
    const cv::Point2f& p = q.keypoints[i].pt;
    const cv::Vec3d v = H * cv::Vec3d(p.x, p.y, 1);
    if (v[2] <= 0) continue;
    const double x = v[0] / v[2], y = v[1] / v[2];
    const long long gx = static_cast<long long>(std::floor(x / cell)), gy = static_cast<long long>(std::floor(y / cell));
    float d1 = 1e30f;
    int b1 = -1;
    near.clear();
    for (long long dx = -3; dx <= 3; ++dx)
      for (long long dy = -3; dy <= 3; ++dy) {
        auto it = grid.find(key(gx + dx, gy + dy));
        if (it == grid.end()) continue;
        for (int j : it->second) {
          const double ex = t.keypoints[j].pt.x - x, ey = t.keypoints[j].pt.y - y, e2 = ex * ex + ey * ey;
          if (e2 > outer2) continue;
          const float d = distance(i, j);
          near.emplace_back(j, d);
          if (e2 <= r2 && d < d1) d1 = d, b1 = j;
        }
      }
    if (b1 < 0) continue;
    float d2 = 1e30f;  // the best rival in the wider neighbourhood
    for (const auto& [j, d] : near)
      if (j != b1) d2 = std::min(d2, d);
    if (!(d1 < ratio * d2)) continue;
    candidates.emplace_back(i, b1, d1);
  }
  return best_match_per_train(candidates, t.keypoints.size());
}

}  // namespace skyfix
