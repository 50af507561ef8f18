#include "skyfix/estimators/localization/draw.h"

#include <opencv2/imgproc.hpp>

#include <string>

namespace skyfix {
namespace {

cv::Mat to_bgr(const cv::Mat& m) {
  cv::Mat out;
  if (m.channels() == 1) cv::cvtColor(m, out, cv::COLOR_GRAY2BGR);
  else if (m.channels() == 4) cv::cvtColor(m, out, cv::COLOR_BGRA2BGR);
  else out = m.clone();
  return out;
}

}  // namespace

cv::Mat draw_localization(const cv::Mat& query_image, const msg::Features& query, const TileMap& map,
                          const LocalizeResult& r) {
  const MapInfo& db = map.info();
  const cv::Mat left = query_image.empty() ? cv::Mat(query.image_size, CV_8UC3, cv::Scalar::all(40)) : to_bgr(query_image);
  cv::Mat right;
  const MapTile* t = r.tile >= 0 ? r.map_tile.get() : nullptr;
  const cv::Mat pixels = t ? (t->image.empty() ? map.tile_image(t->id) : t->image) : cv::Mat();
  if (t && !pixels.empty()) right = to_bgr(pixels);
  else if (t) right = cv::Mat(t->rect.size(), CV_8UC3, cv::Scalar::all(60));
  else right = cv::Mat(left.size(), CV_8UC3, cv::Scalar::all(30));
  const int h = std::max(left.rows, right.rows);
  cv::Mat canvas(h + 28, left.cols + right.cols, CV_8UC3, cv::Scalar::all(0));
  left.copyTo(canvas(cv::Rect(0, 28, left.cols, left.rows)));
  right.copyTo(canvas(cv::Rect(left.cols, 28, right.cols, right.rows)));
  const cv::Point2f ql(0, 28), tl(static_cast<float>(left.cols), 28);
  const bool ok = r.pose.status == msg::FixStatus::kOk;
  if (t) {
    for (std::size_t i = 0; i < r.matches.size(); ++i) {
      if (i >= r.inlier_mask.size() || !r.inlier_mask[i]) continue;
      const cv::Point2f a = query.keypoints[r.matches[i].queryIdx].pt + ql;
      const cv::Point2f b = t->features.keypoints[r.matches[i].trainIdx].pt + tl;
      cv::line(canvas, a, b, ok ? cv::Scalar(60, 220, 60) : cv::Scalar(0, 160, 255), 1, cv::LINE_AA);
      cv::circle(canvas, a, 2, cv::Scalar(0, 255, 255), -1, cv::LINE_AA);
      cv::circle(canvas, b, 2, cv::Scalar(0, 255, 255), -1, cv::LINE_AA);
    }
    // The frame's outline on the tile.
    std::vector<cv::Point> outline;
    const double w = query.image_size.width - 0.5, hh = query.image_size.height - 0.5;
    for (const auto& c : {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(w, -0.5), Eigen::Vector2d(w, hh), Eigen::Vector2d(-0.5, hh)}) {
      const Eigen::Vector2d p = apply_homography(r.H, c);
      outline.emplace_back(cvRound(p.x() + tl.x), cvRound(p.y() + tl.y));
    }
    cv::polylines(canvas, outline, true, ok ? cv::Scalar(255, 128, 0) : cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
  }
  std::string text = std::string(msg::to_string(r.pose.status)) + "  " + std::to_string(r.pose.inliers) + " inliers";
  if (t) text += "  tile " + std::to_string(r.tile) + " (" + (t->source >= 0 && t->source < static_cast<int>(db.sources.size()) ? db.sources[t->source].name : "?") + ")";
  if (!r.pose.reason.empty()) text += "  " + r.pose.reason;
  cv::putText(canvas, text, {6, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              ok ? cv::Scalar(60, 220, 60) : cv::Scalar(0, 160, 255), 1, cv::LINE_AA);
  return canvas;
}

}  // namespace skyfix
