#include "skyfix/estimators/ground/blob_detector.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/camera/gray_image.h"

namespace skyfix {

std::optional<Blob> BlobDetector::detect(const cv::Mat& image) {
  if (image.empty()) throw Error("blob detector: empty image");
  const cv::Mat gray = gray_image(image);
  cv::Mat g;
  gray.convertTo(g, CV_32F);
  if (model_.empty()) {
    model_ = g.clone();
    ++frames_;
    return std::nullopt;
  }
  if (g.size() != model_.size())
    throw Error("blob detector: the image is " + std::to_string(g.cols) + "x" + std::to_string(g.rows) +
                ", earlier frames were " + std::to_string(model_.cols) + "x" + std::to_string(model_.rows));
  ++frames_;
  // The brightness change of the whole frame (light, exposure), removed before the difference.
  const double gain = cv::mean(g)[0] / std::max(1.0, cv::mean(model_)[0]);
  cv::Mat diff = o_.dark ? model_ * gain - g : g - model_ * gain;  // positive where the blob is
  cv::Mat fg = diff > o_.threshold;
  if (o_.open_px > 0) {
    const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * o_.open_px + 1, 2 * o_.open_px + 1));
    cv::morphologyEx(fg, fg, cv::MORPH_OPEN, k);
  }
  std::optional<Blob> best;
  cv::Mat labels, stats, centroids;
  if (frames_ > o_.warmup_frames) {
    const int n = cv::connectedComponentsWithStats(fg, labels, stats, centroids, 8, CV_32S);
    int pick = -1, candidates = 0;
    for (int i = 1; i < n; ++i) {
      const int area = stats.at<int>(i, cv::CC_STAT_AREA);
      if (area < o_.min_area_px || area > o_.max_area_px) continue;
      ++candidates;
      if (pick < 0 || area > stats.at<int>(pick, cv::CC_STAT_AREA)) pick = i;
    }
    if (pick > 0) {
      Blob b;
      b.box = cv::Rect(stats.at<int>(pick, cv::CC_STAT_LEFT), stats.at<int>(pick, cv::CC_STAT_TOP),
                       stats.at<int>(pick, cv::CC_STAT_WIDTH), stats.at<int>(pick, cv::CC_STAT_HEIGHT));
      b.area_px = stats.at<int>(pick, cv::CC_STAT_AREA);
      b.candidates = candidates;
      // Contrast-weighted centroid over the component grown by 2 px, so the anti-aliased rim
      // (below the threshold) counts by its share.
      const cv::Rect roi = (b.box + cv::Size(4, 4) - cv::Point(2, 2)) & cv::Rect(0, 0, g.cols, g.rows);
      double sw = 0, sx = 0, sy = 0, contrast = 0;
      int inside = 0;
      for (int v = roi.y; v < roi.y + roi.height; ++v)
        for (int u = roi.x; u < roi.x + roi.width; ++u) {
          const double w = diff.at<float>(v, u);
          if (labels.at<int>(v, u) == pick) contrast += w, ++inside;
          if (w <= o_.threshold * 0.2) continue;
          sw += w, sx += w * u, sy += w * v;
        }
      b.centre = sw > 0 ? cv::Point2d(sx / sw, sy / sw)
                        : cv::Point2d(centroids.at<double>(pick, 0), centroids.at<double>(pick, 1));
      b.contrast = inside ? contrast / inside : 0;
      b.score = std::min(1.0, b.contrast / o_.threshold / 2);
      best = b;
    }
  }
  // The model learns where there is no blob (the blob's box, grown, is left alone).
  cv::Mat keep = cv::Mat::ones(g.size(), CV_8U);
  if (best) keep(((best->box + cv::Size(8, 8)) - cv::Point(4, 4)) & cv::Rect(0, 0, g.cols, g.rows)).setTo(0);
  cv::accumulateWeighted(g, model_, o_.learning_rate, keep);
  return best;
}

}  // namespace skyfix
