// Dense evidence for a frame -> map homography, apart from the feature matches that built it:
// do the frame's gradient orientations line up with the map's where the model puts them, and
// clearly better there than at any other shift nearby?
//
//   GradientAlignment a = gradient_alignment(frame_gray, frame_valid, map_gray, map_valid, H);
//   if (a.ok && a.margin_z >= 5 && std::hypot(a.shift_px.x, a.shift_px.y) <= 2) ... H is confirmed
//
// Each pixel among the strongest gradients of its image (strong_share) carries its orientation
// modulo 180 degrees, as the doubled angle (cos 2 theta, sin 2 theta), so a contrast reversal
// between seasons or years still agrees. The score of a placement is
//   S(d) = sum_x cos(2 (theta_frame(x) - theta_map(H(x + d))))
// over the pixels strong in both: a cross-correlation of the two doubled-angle fields
// (gradient correlation, Tzimiropoulos, Argyriou, Zafeiriou & Stathaki, IEEE TPAMI 32(9),
// 2010), computed for every frame shift d within +-search_px at once: the real part of the
// FFT cross-correlation of the complex fields c + i s. A frame larger than max_side_px is
// judged scaled down to it (shifts, search and exclusion scaled with it; reported in frame px).
//
// The shifts more than exclusion_px from the peak are placements of this frame on this map that
// are wrong; they carry the structure of both images and its spatial correlation. Two numbers
// judge the peak against them, in units of their standard deviation:
//   z        = (S(peak) - their mean) / sd: how strong the alignment is;
//   margin_z = (S(peak) - their maximum) / sd: how much better it is than the best other
//              placement. A straight field edge or a road aligns along its own length as well
//              as at the true place (the aperture problem), and a look-alike as well as the
//              truth: both give a high z but a small margin.
// No distribution is assumed for S, so these are not probabilities; docs/localization.md has
// what they measure on real maps, right and wrong.
#pragma once

#include <opencv2/core.hpp>

namespace skyfix {

struct GradientAlignmentOptions {
  int search_px = 48;          // shifts tried, frame px each way
  int exclusion_px = 6;        // shifts within this (Chebyshev) of the peak are not compared with it
  double blur_sigma_px = 1.0;  // Gaussian before the gradients
  double strong_share = 0.3;   // pixels kept: this share with the strongest gradient, per image
  int max_side_px = 320;       // larger frames are judged scaled down to this (shifts still in frame px)
};

struct GradientAlignment {
  bool ok = false;       // false: no pixels, or too few shifts to compare
  cv::Point2d shift_px;  // the peak, frame px: the frame is best placed by H * T(shift)
  double z = 0;          // (peak - mean) / sd of the shifts away from it
  double margin_z = 0;   // (peak - their maximum) / sd
  double peak = 0, null_mean = 0, null_sd = 0, null_max = 0;
  int pixels = 0;  // frame pixels strong in both images at the peak
};

// frame_gray, map_gray: 8-bit, one channel. frame_valid, map_valid: CV_8U, nonzero where the
// image has data (empty: all of it). H: frame px -> map px.
GradientAlignment gradient_alignment(const cv::Mat& frame_gray, const cv::Mat& frame_valid, const cv::Mat& map_gray,
                                     const cv::Mat& map_valid, const cv::Matx33d& H,
                                     const GradientAlignmentOptions& o = {});

}  // namespace skyfix
