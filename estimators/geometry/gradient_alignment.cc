#include "skyfix/estimators/geometry/gradient_alignment.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace skyfix {
namespace {

// The doubled-angle field (cos 2 theta, sin 2 theta) of an image's strongest gradients, with
// their weight (1), and 0 elsewhere and off `valid`.
struct DoubledAngles {
  cv::Mat c, s, w;
};

DoubledAngles doubled_angles(const cv::Mat& gray, const cv::Mat& valid, const GradientAlignmentOptions& o) {
  cv::Mat f;
  gray.convertTo(f, CV_32F);
  if (o.blur_sigma_px > 0) cv::GaussianBlur(f, f, cv::Size(), o.blur_sigma_px);
  cv::Mat gx, gy;
  cv::Sobel(f, gx, CV_32F, 1, 0, 3);
  cv::Sobel(f, gy, CV_32F, 0, 1, 3);
  const cv::Mat mag2 = gx.mul(gx) + gy.mul(gy);
  // Pixels whose blur and Sobel stencils stay on valid pixels (no edge at a border).
  cv::Mat ok;
  if (valid.empty())
    ok = cv::Mat(gray.size(), CV_8U, cv::Scalar(255));
  else
    cv::erode(valid != 0, ok, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(9, 9)));
  std::vector<float> m;
  m.reserve(gray.total());
  for (int y = 0; y < gray.rows; ++y) {
    const float* q = mag2.ptr<float>(y);
    const uchar* k = ok.ptr<uchar>(y);
    for (int x = 0; x < gray.cols; ++x)
      if (k[x]) m.push_back(q[x]);
  }
  float cut = INFINITY;
  if (!m.empty()) {
    const std::size_t k = static_cast<std::size_t>((1 - o.strong_share) * (m.size() - 1));
    std::nth_element(m.begin(), m.begin() + k, m.end());
    cut = std::max(m[k], 1e-6f);
  }
  DoubledAngles d;
  const cv::Mat strong = (mag2 >= cut) & ok;
  strong.convertTo(d.w, CV_32F, 1.0 / 255);
  const cv::Mat inv = d.w / cv::max(mag2, 1e-12);  // 1 / |g|^2 where strong, else 0
  d.c = (gx.mul(gx) - gy.mul(gy)).mul(inv);
  d.s = (2 * gx.mul(gy)).mul(inv);
  return d;
}

// The real part of sum_x z_image(x + d) conj(z_template(x)) for d in [0, n)^2, z = c + i s: the
// doubled-angle agreement sum_x cos 2(theta_image - theta_template) at every offset.
cv::Mat correlate(const DoubledAngles& image, const DoubledAngles& templ, int n) {
  const cv::Size size(cv::getOptimalDFTSize(image.c.cols), cv::getOptimalDFTSize(image.c.rows));
  auto spectrum = [&](const DoubledAngles& d) {
    cv::Mat planes[] = {cv::Mat::zeros(size, CV_32F), cv::Mat::zeros(size, CV_32F)};
    d.c.copyTo(planes[0](cv::Rect(0, 0, d.c.cols, d.c.rows)));
    d.s.copyTo(planes[1](cv::Rect(0, 0, d.s.cols, d.s.rows)));
    cv::Mat z;
    cv::merge(planes, 2, z);
    cv::dft(z, z, cv::DFT_COMPLEX_OUTPUT);
    return z;
  };
  cv::Mat product, corr;
  cv::mulSpectrums(spectrum(image), spectrum(templ), product, 0, true);
  cv::dft(product, corr, cv::DFT_INVERSE | cv::DFT_SCALE | cv::DFT_COMPLEX_OUTPUT);
  cv::Mat planes[2];
  cv::split(corr, planes);
  return planes[0](cv::Rect(0, 0, n, n)).clone();
}

// A score surface judged: its peak, and the shifts more than `exclusion` from it (the
// null): their mean, standard deviation and maximum.
struct Judged {
  cv::Point peak;
  double best = 0, mean = 0, sd = 0, max_far = -INFINITY;
  bool ok = false;
};

Judged judge(const cv::Mat& score, int exclusion) {
  Judged j;
  cv::minMaxLoc(score, nullptr, &j.best, nullptr, &j.peak);
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int y = 0; y < score.rows; ++y)
    for (int x = 0; x < score.cols; ++x) {
      if (std::max(std::abs(x - j.peak.x), std::abs(y - j.peak.y)) <= exclusion) continue;
      const double v = score.at<float>(y, x);
      sum += v, sum2 += v * v, ++n;
      j.max_far = std::max(j.max_far, v);
    }
  if (n < 10) return j;
  j.mean = sum / n;
  j.sd = std::sqrt(std::max(0.0, sum2 / n - j.mean * j.mean));
  j.ok = j.sd > 0;
  return j;
}

}  // namespace

GradientAlignment gradient_alignment(const cv::Mat& frame_gray, const cv::Mat& frame_valid, const cv::Mat& map_gray,
                                     const cv::Mat& map_valid, const cv::Matx33d& H,
                                     const GradientAlignmentOptions& o) {
  GradientAlignment r;
  if (frame_gray.empty() || map_gray.empty() || o.search_px <= o.exclusion_px) return r;
  // Frames larger than max_side_px are judged at a scale k < 1 (cost grows with the area);
  // shifts, search and exclusion are scaled with them, and reported in frame px.
  const double k = std::min(1.0, double(o.max_side_px) / std::max(frame_gray.cols, frame_gray.rows));
  cv::Mat frame = frame_gray, fvalid = frame_valid;
  cv::Matx33d Hk = H;
  if (k < 1) {
    cv::resize(frame_gray, frame, cv::Size(), k, k, cv::INTER_AREA);
    if (!frame_valid.empty()) cv::resize(frame_valid, fvalid, frame.size(), 0, 0, cv::INTER_NEAREST);
    Hk = H * cv::Matx33d(1 / k, 0, 0, 0, 1 / k, 0, 0, 0, 1);
  }
  const int R = std::max(2, static_cast<int>(std::lround(o.search_px * k)));
  const int exclusion = std::max(1, static_cast<int>(std::lround(o.exclusion_px * k)));
  // A canvas R px wider than the frame on every side; canvas (u, v) is frame (u - R, v - R),
  // and the map is resampled there through H, from the part of the map the canvas covers.
  const cv::Size canvas(frame.cols + 2 * R, frame.rows + 2 * R);
  cv::Matx33d canvas_to_map = Hk * cv::Matx33d(1, 0, -R, 0, 1, -R, 0, 0, 1);
  std::vector<cv::Point2f> corners{
      {0, 0}, {canvas.width - 1.f, 0}, {canvas.width - 1.f, canvas.height - 1.f}, {0, canvas.height - 1.f}},
      on;
  cv::perspectiveTransform(corners, on, cv::Matx33f(canvas_to_map));
  const cv::Rect box = cv::boundingRect(on) + cv::Size(2, 2) - cv::Point(1, 1);
  const cv::Rect roi = box & cv::Rect(0, 0, map_gray.cols, map_gray.rows);
  if (roi.area() == 0) return r;
  canvas_to_map = cv::Matx33d(1, 0, -roi.x, 0, 1, -roi.y, 0, 0, 1) * canvas_to_map;
  const cv::Mat map_part = map_gray(roi);
  const cv::Mat on_map = map_valid.empty() ? cv::Mat(roi.size(), CV_8U, cv::Scalar(255)) : map_valid(roi);
  cv::Mat warped, valid;
  cv::warpPerspective(map_part, warped, canvas_to_map, canvas, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                      cv::BORDER_CONSTANT, 0);
  cv::warpPerspective(on_map, valid, canvas_to_map, canvas, cv::INTER_NEAREST | cv::WARP_INVERSE_MAP,
                      cv::BORDER_CONSTANT, 0);
  const DoubledAngles f = doubled_angles(frame, fvalid, o), m = doubled_angles(warped, valid, o);
  // Frame at canvas offset (R + dx, R + dy) = frame shift d: the score for every d at once,
  // as the real part of the cross-correlation of the complex fields c + i s (one FFT each).
  const cv::Mat score = correlate(m, f, 2 * R + 1);
  const Judged j = judge(score, exclusion);
  if (!j.ok) return r;
  r.ok = true;
  r.peak = j.best, r.null_mean = j.mean, r.null_sd = j.sd, r.null_max = j.max_far;
  r.pixels = static_cast<int>(cv::sum(m.w(cv::Rect(j.peak.x, j.peak.y, f.w.cols, f.w.rows)).mul(f.w))[0]);
  r.shift_px = cv::Point2d((j.peak.x - R) / k, (j.peak.y - R) / k);
  r.z = (r.peak - r.null_mean) / r.null_sd;
  r.margin_z = (r.peak - r.null_max) / r.null_sd;
  return r;
}

}  // namespace skyfix
