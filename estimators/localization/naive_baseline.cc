#include "skyfix/estimators/localization/naive_baseline.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>

namespace skyfix {

LocalizeResult naive_localize(const msg::Features& q, const MapDatabase& db) {
  LocalizeResult r;
  r.search = "global";
  r.pose.source = "naive";
  r.pose.status = msg::FixStatus::kLost;
  r.pose.reason = "no homography on any tile";
  const int norm = q.descriptors.type() == CV_8U ? cv::NORM_HAMMING : cv::NORM_L2;
  cv::BFMatcher bf(norm);
  int best_inliers = 0;
  for (const auto& t : db.tiles) {
    if (q.descriptors.empty() || t.features.descriptors.rows < 2) continue;
    std::vector<std::vector<cv::DMatch>> knn;
    bf.knnMatch(q.descriptors, t.features.descriptors, knn, 2);
    std::vector<cv::DMatch> good;
    std::vector<cv::Point2f> a, b;
    for (const auto& k : knn)
      if (k.size() == 2 && k[0].distance < 0.75f * k[1].distance) {
        good.push_back(k[0]);
        a.push_back(q.keypoints[k[0].queryIdx].pt);
        b.push_back(t.features.keypoints[k[0].trainIdx].pt);
      }
    if (good.size() < 4) continue;
    std::vector<unsigned char> mask;
    const cv::Mat H = cv::findHomography(a, b, cv::RANSAC, 5.0, mask);
    if (H.empty()) continue;
    int n = 0;
    for (auto m : mask) n += m ? 1 : 0;
    if (n <= best_inliers) continue;
    best_inliers = n;
    r.tile = t.id;
    r.H = cv::Matx33d(H);
    r.matches = good;
    r.inlier_mask = mask;
  }
  if (r.tile < 0) return r;
  const MapTile& t = db.tiles[r.tile];
  const Eigen::Vector2d en = t.utm_of(apply_homography(r.H, frame_centre(q.image_size)));
  r.pose.status = msg::FixStatus::kOk;
  r.pose.reason.clear();
  r.pose.inliers = best_inliers;
  r.pose.east_m = en.x(), r.pose.north_m = en.y();
  r.pose.utm_zone = db.utm_zone;
  const geo::LatLon ll = geo::from_utm({en.x(), en.y(), db.utm_zone, db.north});
  r.pose.lat_deg = ll.lat_deg, r.pose.lon_deg = ll.lon_deg;
  return r;
}

}  // namespace skyfix
