// The Crete et al. (2007) blur metric written out step by step from the paper, with plain
// loops and no OpenCV filtering: the independent implementation the tests compare
// crete_blur() against. Input: an 8-bit single-channel luminance image.
#pragma once

#include <opencv2/core.hpp>

#include <cmath>
#include <vector>

#include "skyfix/estimators/georef/blur.h"

namespace skyfix::testing {

inline BlurScore crete_blur_reference(const cv::Mat& gray) {
  const int m = gray.rows, n = gray.cols;
  auto F = [&](int i, int j) { return static_cast<double>(gray.at<uchar>(i, j)); };
  // Step 1: B_ver = h_v * F (9 taps down the column), B_hor = h_h * F (9 taps along the row),
  // defined where the window lies inside the image.
  std::vector<double> bv(static_cast<std::size_t>(m) * n, NAN), bh(static_cast<std::size_t>(m) * n, NAN);
  for (int i = 4; i < m - 4; ++i)
    for (int j = 0; j < n; ++j) {
      double s = 0;
      for (int k = -4; k <= 4; ++k) s += F(i + k, j);
      bv[i * n + j] = s / 9.0;
    }
  for (int i = 0; i < m; ++i)
    for (int j = 4; j < n - 4; ++j) {
      double s = 0;
      for (int k = -4; k <= 4; ++k) s += F(i, j + k);
      bh[i * n + j] = s / 9.0;
    }
  // Steps 2-4: differences, the variation removed, the sums (where both ends are defined).
  double sfv = 0, svv = 0, sfh = 0, svh = 0;
  for (int i = 1; i < m; ++i)
    for (int j = 0; j < n; ++j) {
      const double b1 = bv[i * n + j], b0 = bv[(i - 1) * n + j];
      if (std::isnan(b1) || std::isnan(b0)) continue;
      const double dF = std::fabs(F(i, j) - F(i - 1, j)), dB = std::fabs(b1 - b0);
      sfv += dF;
      svv += dF - dB > 0 ? dF - dB : 0;
    }
  for (int i = 0; i < m; ++i)
    for (int j = 1; j < n; ++j) {
      const double b1 = bh[i * n + j], b0 = bh[i * n + j - 1];
      if (std::isnan(b1) || std::isnan(b0)) continue;
      const double dF = std::fabs(F(i, j) - F(i, j - 1)), dB = std::fabs(b1 - b0);
      sfh += dF;
      svh += dF - dB > 0 ? dF - dB : 0;
    }
  // Steps 5-6.
  BlurScore r;
  r.vertical = (sfv - svv) / sfv;
  r.horizontal = (sfh - svh) / sfh;
  r.blur = r.vertical > r.horizontal ? r.vertical : r.horizontal;
  return r;
}

}  // namespace skyfix::testing
