// Sparse optical-flow tracking between consecutive frames: Shi–Tomasi corners
// (cv::goodFeaturesToTrack), pyramidal Lucas–Kanade (cv::calcOpticalFlowPyrLK), a
// forward–backward check, and re-detection that keeps the tracks spread over the image.
//
//   KltTracker klt(KltOptions{});
//   for (const cv::Mat& gray : frames) {
//     const KltResult r = klt.track(gray);   // pairs previous -> current of surviving tracks
//   }
//
// Spread: the image is cut into grid x grid cells and each cell holds at most
// max_tracks / grid^2 tracks; cells that fell below half of that are refilled with the
// strongest corners at least min_distance_px from every live track.
//
// A mask (set_mask: 0 = not used) keeps the tracks where the method downstream uses them, e.g.
// the cone of a fisheye that a ground-plane odometry keeps (ray_cone_mask): corners are
// detected only inside it, tracks that leave it are dropped, and the max_tracks budget is
// shared among the cells by their area inside it.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

#include "skyfix/core/params/params.h"

namespace skyfix {

struct KltOptions {
  int max_tracks = 300;         // tracks kept alive
  int grid = 4;                 // cells per side for spreading tracks
  double quality = 0.01;        // Shi–Tomasi quality level (fraction of the best corner)
  double min_distance_px = 12;  // between corners
  int window_px = 17;           // LK search window (odd)
  int pyramid_levels = 4;       // LK pyramid levels above the full image
  double fb_max_px = 1.0;       // forward–backward error limit
  int max_iterations = 20;      // LK iterations per level
  template <class O>
  static void declare_fields(Schema<O>& s);
  static void declare(Schema<KltOptions>& s) { declare_fields(s); }
};

struct KltResult {
  std::vector<cv::Point2f> previous, current;  // surviving tracks, previous frame -> this frame
  std::vector<long> ids;                       // track identities (stable across frames)
  int tracked = 0;     // tracks that entered this frame
  int lost_flow = 0;   // LK found no solution or left the image
  int lost_fb = 0;     // failed the forward–backward check
  int lost_mask = 0;   // left the mask
  int detected = 0;    // new tracks started on this frame
  bool first = false;  // no previous frame: nothing to pair
};

class KltTracker {
 public:
  explicit KltTracker(const KltOptions& o);
  // Tracks the previous frame's points into `gray` (8-bit, one channel), then re-detects.
  KltResult track(const cv::Mat& gray);
  // Where tracks are kept (8-bit, the frames' size, non-zero = kept); empty: the whole image.
  // Throws on another type; a frame of another size than a non-empty mask throws in track().
  void set_mask(cv::Mat mask);
  int live_tracks() const { return static_cast<int>(points_.size()); }

 private:
  void detect(const cv::Mat& gray, KltResult& r);

  KltOptions o_;
  cv::Mat mask_;                  // where tracks are kept (empty: everywhere)
  std::vector<int> cell_budget_;  // tracks per grid cell (from the mask's area in each)
  std::vector<cv::Mat> pyramid_;  // previous frame
  std::vector<cv::Point2f> points_;
  std::vector<long> ids_;
  long next_id_ = 0;
};

template <class O>
void KltOptions::declare_fields(Schema<O>& s) {
  using T = KltOptions;
  s.template param<int>("max_tracks", &T::max_tracks).range(8, 20000).doc("tracks kept alive");
  s.template param<int>("grid", &T::grid).range(1, 32).doc("cells per side; each holds at most max_tracks/grid^2 tracks");
  s.template param<double>("quality", &T::quality).range(1e-4, 1).doc("Shi-Tomasi quality level (fraction of the best)");
  s.template param<double>("min_distance_px", &T::min_distance_px).range(1, 500).unit("px").doc("between corners");
  s.template param<int>("window_px", &T::window_px).range(5, 101).unit("px").doc("Lucas-Kanade window (odd)");
  s.template param<int>("pyramid_levels", &T::pyramid_levels)
      .range(0, 8)
      .doc("pyramid levels above the full image (each doubles the largest motion tracked)");
  s.template param<double>("fb_max_px", &T::fb_max_px)
      .range(0.01, 100)
      .unit("px")
      .doc("forward-backward check: drop a track whose back-tracked point misses its start by more");
  s.template param<int>("max_iterations", &T::max_iterations).range(1, 200).doc("Lucas-Kanade iterations per level");
}

}  // namespace skyfix
