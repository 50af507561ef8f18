// Test images: texture at every scale, as a landscape has (fields, roads, furrows), for
// feature matching and blur tests that need no world.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace skyfix::testing {

// Grey 8-bit noise smoothed at 1, 2, 4 ... max_scale pixels and summed, stretched to 0..255.
inline cv::Mat multiscale_texture(int w, int h, int seed, double max_scale = 32) {
  cv::RNG rng(seed);
  cv::Mat sum = cv::Mat::zeros(h, w, CV_32F);
  for (double scale = 1; scale <= max_scale; scale *= 2) {
    cv::Mat noise(h, w, CV_32F), smooth;
    rng.fill(noise, cv::RNG::UNIFORM, 0.0, 1.0);
    cv::GaussianBlur(noise, smooth, {0, 0}, scale);
    cv::normalize(smooth, smooth, 0, 1, cv::NORM_MINMAX);
    sum += smooth;
  }
  cv::Mat img;
  cv::normalize(sum, sum, 0, 255, cv::NORM_MINMAX);
  sum.convertTo(img, CV_8U);
  return img;
}

}  // namespace skyfix::testing
