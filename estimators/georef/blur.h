// The no-reference blur metric of Crete, Dolmiere, Ladret and Nicolas, "The blur effect:
// perception and estimation with a new no-reference perceptual blur metric", SPIE Human
// Vision and Electronic Imaging XII, 2007. 0 is sharp, 1 is as blurred as an image can get.
//
//   double b = crete_blur(cv::imread("IMG_0447.jpg"));   // > 0.35: too blurred to keep
//
// The steps, as published, on the luminance F (m rows, n columns):
//   1. re-blur with a 9-tap mean, vertically and horizontally:
//        B_ver = h_v * F,  B_hor = h_h * F,  h_v = (1/9)[1 1 1 1 1 1 1 1 1]^T, h_h = h_v^T
//   2. neighbour differences of F and of the re-blurred images:
//        D_F_ver(i,j) = |F(i,j) - F(i-1,j)|,  D_F_hor(i,j) = |F(i,j) - F(i,j-1)|
//        D_B_ver(i,j) = |B_ver(i,j) - B_ver(i-1,j)|,  D_B_hor(i,j) = |B_hor(i,j) - B_hor(i,j-1)|
//   3. the variation the re-blur removed: V_ver = max(0, D_F_ver - D_B_ver), V_hor likewise
//   4. sums over the image: s_F_ver = sum D_F_ver, s_V_ver = sum V_ver (and _hor)
//   5. normalised: b_F_ver = (s_F_ver - s_V_ver) / s_F_ver, b_F_hor likewise
//   6. blur = max(b_F_ver, b_F_hor)
// The paper writes its sums for the image's interior and says nothing of its border. Here a
// difference enters the sums only when both its pixels' 9-tap windows lie inside the image
// (rows 4 .. m-5 for the vertical terms, columns 4 .. n-5 for the horizontal ones), so no
// padding rule changes the result. Luminance: BT.601 (OpenCV's BGR -> gray), in [0, 255].
#pragma once

#include <opencv2/core.hpp>

namespace skyfix {

struct BlurScore {
  double blur = 0;  // max of the two below
  double vertical = 0, horizontal = 0;
};

// Throws Error for an image smaller than 10 x 10 pixels or without any variation.
BlurScore crete_blur_score(const cv::Mat& image);
inline double crete_blur(const cv::Mat& image) { return crete_blur_score(image).blur; }

}  // namespace skyfix
