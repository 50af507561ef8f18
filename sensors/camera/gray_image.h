// A frame's pixels as one gray channel, for the algorithms that work on intensity (features,
// the dense check, KLT, the blur metric).
//
//   cv::Mat g = gray_image(frame.pixels);   // BGR or BGRA converted; gray shared, not copied
#pragma once

#include <opencv2/core.hpp>

namespace skyfix {

// 3 channels: BGR to gray; 4: BGRA to gray; any other count: the image itself (shared). The
// depth is kept.
cv::Mat gray_image(const cv::Mat& image);

}  // namespace skyfix
