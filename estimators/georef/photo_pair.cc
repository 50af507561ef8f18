#include "skyfix/estimators/georef/photo_pair.h"

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "skyfix/sensors/camera/gray_image.h"

namespace skyfix {
namespace {

// Gray, at most `max_side` pixels on its long side; returns the scale applied.
double prepare(const cv::Mat& in, cv::Mat& out, int max_side) {
  const cv::Mat gray = gray_image(in);
  const double s = std::min(1.0, double(max_side) / std::max(in.cols, in.rows));
  if (s < 1)
    cv::resize(gray, out, {}, s, s, cv::INTER_AREA);
  else
    out = gray;
  return s;
}

// Matched points at the matching size (b's, a's) and the scales applied to a and b.
struct Matched {
  std::vector<cv::Point2f> pb, pa;
  double sa = 1, sb = 1;
};

std::optional<Matched> match(const cv::Mat& image_a, const cv::Mat& image_b, int min_inliers, int max_side) {
  if (image_a.empty() || image_b.empty()) return std::nullopt;
  cv::Mat a, b;
  Matched r;
  r.sa = prepare(image_a, a, max_side), r.sb = prepare(image_b, b, max_side);
  auto orb = cv::ORB::create(3000);
  std::vector<cv::KeyPoint> ka, kb;
  cv::Mat da, db;
  orb->detectAndCompute(a, cv::noArray(), ka, da);
  orb->detectAndCompute(b, cv::noArray(), kb, db);
  if (da.empty() || db.empty()) return std::nullopt;
  cv::BFMatcher matcher(cv::NORM_HAMMING, true);
  std::vector<cv::DMatch> m;
  matcher.match(db, da, m);
  if (static_cast<int>(m.size()) < min_inliers) return std::nullopt;
  for (const auto& x : m) {
    r.pb.push_back(kb[x.queryIdx].pt);
    r.pa.push_back(ka[x.trainIdx].pt);
  }
  return r;
}

}  // namespace

double PhotoSimilarity::scale() const { return std::hypot(b_to_a(0, 0), b_to_a(1, 0)); }

std::optional<PhotoSimilarity> photo_similarity(const cv::Mat& image_a, const cv::Mat& image_b, int min_inliers,
                                                int max_side) {
  const auto m = match(image_a, image_b, min_inliers, max_side);
  if (!m) return std::nullopt;
  cv::Mat inliers;
  const cv::Mat s = cv::estimateAffinePartial2D(m->pb, m->pa, inliers, cv::RANSAC, 4.0, 5000, 0.999);
  if (s.empty()) return std::nullopt;
  PhotoSimilarity r;
  r.inliers = cv::countNonZero(inliers);
  if (r.inliers < min_inliers) return std::nullopt;
  // Full-size b -> matching size (x sb) -> a at matching size (s) -> full-size a (/ sa).
  for (int i = 0; i < 2; ++i) {
    r.b_to_a(i, 0) = s.at<double>(i, 0) * m->sb / m->sa;
    r.b_to_a(i, 1) = s.at<double>(i, 1) * m->sb / m->sa;
    r.b_to_a(i, 2) = s.at<double>(i, 2) / m->sa;
  }
  return r;
}

std::optional<PhotoHomography> photo_homography(const cv::Mat& image_a, const cv::Mat& image_b, int min_inliers,
                                                int max_side) {
  const auto m = match(image_a, image_b, min_inliers, max_side);
  if (!m) return std::nullopt;
  cv::Mat inliers;
  const cv::Mat h = cv::findHomography(m->pb, m->pa, cv::RANSAC, 4.0, inliers, 5000, 0.999);
  if (h.empty()) return std::nullopt;
  PhotoHomography r;
  r.inliers = cv::countNonZero(inliers);
  if (r.inliers < min_inliers) return std::nullopt;
  Eigen::Matrix3d H;
  cv::cv2eigen(h, H);
  const Eigen::Matrix3d Sa = Eigen::Vector3d(1 / m->sa, 1 / m->sa, 1).asDiagonal();
  const Eigen::Matrix3d Sb = Eigen::Vector3d(m->sb, m->sb, 1).asDiagonal();
  r.b_to_a = Sa * H * Sb;
  return r;
}

}  // namespace skyfix
