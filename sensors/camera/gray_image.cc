#include "skyfix/sensors/camera/gray_image.h"

#include <opencv2/imgproc.hpp>

namespace skyfix {

cv::Mat gray_image(const cv::Mat& image) {
  cv::Mat gray;
  if (image.channels() == 3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4)
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  else
    gray = image;
  return gray;
}

}  // namespace skyfix
