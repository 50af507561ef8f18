#include "skyfix/estimators/ground/detection_sync.h"

#include <algorithm>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

SyncedPixels DetectionInterpolator::add(double t_set, const std::vector<TimedPixel>& frames) {
  if (frames.size() != last_.size())
    throw Error("DetectionInterpolator: " + std::to_string(frames.size()) + " frames for " +
                std::to_string(last_.size()) + " cameras");
  SyncedPixels s;
  s.interpolated = true;
  for (std::size_t c = 0; c < frames.size(); ++c) {
    const TimedPixel& f = frames[c];
    s.skew_s = std::max(s.skew_s, f.t_s - t_set);
    Eigen::Vector2d px = f.pixel;
    if (f.t_s > t_set) {
      const TimedPixel& p = last_[c];
      const bool bracketed = o_.interpolate && have_[c] && p.t_s <= t_set && f.t_s - p.t_s <= o_.max_gap_s;
      if (bracketed)
        px = p.pixel + (t_set - p.t_s) / (f.t_s - p.t_s) * (f.pixel - p.pixel);
      else
        s.interpolated = false;
    }
    s.pixels.push_back(px);
    last_[c] = f;
    have_[c] = true;
  }
  return s;
}

}  // namespace skyfix
