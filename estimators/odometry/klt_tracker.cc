#include "skyfix/estimators/odometry/klt_tracker.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <numeric>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

KltTracker::KltTracker(const KltOptions& o) : o_(o) {
  if (o_.window_px % 2 == 0) ++o_.window_px;
}

void KltTracker::set_mask(cv::Mat mask) {
  if (!mask.empty() && mask.type() != CV_8UC1) throw Error("klt: the mask must be an 8-bit single-channel image");
  mask_ = std::move(mask);
  cell_budget_.clear();
  if (mask_.empty()) return;
  // Each cell's share of max_tracks is its share of the mask's area.
  const int g = std::max(1, o_.grid);
  const int cw = (mask_.cols + g - 1) / g, ch = (mask_.rows + g - 1) / g;
  std::vector<double> area(g * g, 0);
  for (int cy = 0; cy < g; ++cy)
    for (int cx = 0; cx < g; ++cx) {
      const cv::Rect cell = cv::Rect(cx * cw, cy * ch, cw, ch) & cv::Rect(0, 0, mask_.cols, mask_.rows);
      area[cy * g + cx] = cell.area() > 0 ? cv::countNonZero(mask_(cell)) : 0;
    }
  const double total = std::accumulate(area.begin(), area.end(), 0.0);
  if (total <= 0) throw Error("klt: the mask keeps no pixel");
  for (double a : area) cell_budget_.push_back(a > 0 ? std::max(1, static_cast<int>(o_.max_tracks * a / total)) : 0);
}

KltResult KltTracker::track(const cv::Mat& gray) {
  if (gray.empty() || gray.type() != CV_8UC1) throw Error("klt: frames must be 8-bit single-channel images");
  if (!mask_.empty() && mask_.size() != gray.size())
    throw Error("klt: frames are " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) + " but the mask is " +
                std::to_string(mask_.cols) + "x" + std::to_string(mask_.rows));
  KltResult r;
  std::vector<cv::Mat> pyramid;
  const cv::Size win(o_.window_px, o_.window_px);
  cv::buildOpticalFlowPyramid(gray, pyramid, win, o_.pyramid_levels);
  r.first = pyramid_.empty();
  if (!r.first && !points_.empty()) {
    r.tracked = static_cast<int>(points_.size());
    const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, o_.max_iterations, 0.01);
    std::vector<cv::Point2f> fwd, back;
    std::vector<unsigned char> st_f, st_b;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(pyramid_, pyramid, points_, fwd, st_f, err, win, o_.pyramid_levels, term);
    back = points_;  // start the backward pass at the true origin: fast convergence
    cv::calcOpticalFlowPyrLK(pyramid, pyramid_, fwd, back, st_b, err, win, o_.pyramid_levels, term,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
    const cv::Rect2f inside(0, 0, static_cast<float>(gray.cols - 1), static_cast<float>(gray.rows - 1));
    std::vector<cv::Point2f> kept;
    std::vector<long> kept_ids;
    for (std::size_t i = 0; i < points_.size(); ++i) {
      if (!st_f[i] || !inside.contains(fwd[i])) {
        ++r.lost_flow;
        continue;
      }
      const cv::Point2f d = back[i] - points_[i];
      if (!st_b[i] || d.x * d.x + d.y * d.y > o_.fb_max_px * o_.fb_max_px) {
        ++r.lost_fb;
        continue;
      }
      if (!mask_.empty() && !mask_.at<unsigned char>(static_cast<int>(fwd[i].y + 0.5f), static_cast<int>(fwd[i].x + 0.5f))) {
        ++r.lost_mask;
        continue;
      }
      r.previous.push_back(points_[i]);
      r.current.push_back(fwd[i]);
      r.ids.push_back(ids_[i]);
      kept.push_back(fwd[i]);
      kept_ids.push_back(ids_[i]);
    }
    points_ = std::move(kept);
    ids_ = std::move(kept_ids);
  }
  detect(gray, r);
  pyramid_ = std::move(pyramid);
  return r;
}

void KltTracker::detect(const cv::Mat& gray, KltResult& r) {
  const int g = std::max(1, o_.grid);
  const int per_cell = std::max(1, o_.max_tracks / (g * g));
  const int cw = (gray.cols + g - 1) / g, ch = (gray.rows + g - 1) / g;
  std::vector<int> count(g * g, 0);
  for (const auto& p : points_) {
    const int cx = std::min(g - 1, static_cast<int>(p.x) / cw), cy = std::min(g - 1, static_cast<int>(p.y) / ch);
    ++count[cy * g + cx];
  }
  cv::Mat mask;  // built lazily: most frames refill no cell
  const int border = o_.window_px / 2 + 1;
  for (int cy = 0; cy < g; ++cy)
    for (int cx = 0; cx < g; ++cx) {
      const int have = count[cy * g + cx];
      const int budget = cell_budget_.empty() ? per_cell : cell_budget_[cy * g + cx];
      if (budget == 0 || have * 2 >= budget) continue;
      if (mask.empty()) {
        mask = cv::Mat(gray.size(), CV_8U, cv::Scalar(0));
        cv::rectangle(mask, cv::Rect(border, border, gray.cols - 2 * border, gray.rows - 2 * border), 255, cv::FILLED);
        if (!mask_.empty()) cv::bitwise_and(mask, mask_, mask);
        for (const auto& p : points_) cv::circle(mask, p, static_cast<int>(o_.min_distance_px), 0, cv::FILLED);
      }
      const cv::Rect cell = cv::Rect(cx * cw, cy * ch, cw, ch) & cv::Rect(0, 0, gray.cols, gray.rows);
      std::vector<cv::Point2f> corners;
      cv::goodFeaturesToTrack(gray(cell), corners, budget - have, o_.quality, o_.min_distance_px, mask(cell));
      for (auto c : corners) {
        c += cv::Point2f(static_cast<float>(cell.x), static_cast<float>(cell.y));
        points_.push_back(c);
        ids_.push_back(next_id_++);
        ++r.detected;
      }
    }
  if (r.detected > 0 && !points_.empty()) {
    // Sub-pixel corners for the new tracks only.
    std::vector<cv::Point2f> fresh(points_.end() - r.detected, points_.end());
    cv::cornerSubPix(gray, fresh, cv::Size(3, 3), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10, 0.03));
    std::copy(fresh.begin(), fresh.end(), points_.end() - r.detected);
  }
}

}  // namespace skyfix
