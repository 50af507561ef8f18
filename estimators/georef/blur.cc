#include "skyfix/estimators/georef/blur.h"

#include <opencv2/imgproc.hpp>

#include <string>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/camera/gray_image.h"

namespace skyfix {
namespace {

constexpr int kTaps = 9, kHalf = kTaps / 2;

// (s_F - s_V) / s_F along one direction: `dy`, `dx` is the neighbour step (1,0) vertical or
// (0,1) horizontal; B is F re-blurred along that direction.
double directional_blur(const cv::Mat& F, const cv::Mat& B, int dy, int dx) {
  const int y0 = dy ? kHalf + 1 : 0, y1 = dy ? F.rows - kHalf : F.rows;  // rows whose pair is inside
  const int x0 = dx ? kHalf + 1 : 0, x1 = dx ? F.cols - kHalf : F.cols;
  double s_f = 0, s_v = 0;
  for (int y = y0; y < y1; ++y) {
    const double* f = F.ptr<double>(y);
    const double* fp = F.ptr<double>(y - dy);
    const double* b = B.ptr<double>(y);
    const double* bp = B.ptr<double>(y - dy);
    for (int x = x0; x < x1; ++x) {
      const double d_f = std::abs(f[x] - fp[x - dx]);
      const double d_b = std::abs(b[x] - bp[x - dx]);
      s_f += d_f;
      s_v += std::max(0.0, d_f - d_b);
    }
  }
  if (s_f <= 0) throw Error("blur metric: the image has no variation (every pixel is the same)");
  return (s_f - s_v) / s_f;
}

}  // namespace

BlurScore crete_blur_score(const cv::Mat& image) {
  if (image.empty() || image.rows < 2 * kTaps || image.cols < 2 * kTaps)
    throw Error("blur metric: the image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                " pixels; it needs at least 18x18");
  const cv::Mat gray = gray_image(image);
  cv::Mat F;
  gray.convertTo(F, CV_64F, image.depth() == CV_16U ? 255.0 / 65535.0 : 1.0);
  // The 9-tap means. Pixels within 4 of the border see the padding; their differences are
  // left out of the sums above.
  cv::Mat B_ver, B_hor;
  const cv::Mat h = cv::Mat::ones(kTaps, 1, CV_64F) / kTaps;
  cv::sepFilter2D(F, B_ver, CV_64F, cv::Mat::ones(1, 1, CV_64F), h, {-1, -1}, 0, cv::BORDER_REPLICATE);
  cv::sepFilter2D(F, B_hor, CV_64F, h, cv::Mat::ones(1, 1, CV_64F), {-1, -1}, 0, cv::BORDER_REPLICATE);
  BlurScore s;
  s.vertical = directional_blur(F, B_ver, 1, 0);
  s.horizontal = directional_blur(F, B_hor, 0, 1);
  s.blur = std::max(s.vertical, s.horizontal);
  return s;
}

}  // namespace skyfix
