// The dense check's alignment: it finds the shift of a frame off its model, survives a
// contrast reversal, and gives no margin to a wrong place or to a lone straight edge.
#include "skyfix/estimators/geometry/gradient_alignment.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace skyfix {
namespace {

// A 600 x 600 map with structure at several scales: smoothed noise, fields and roads.
cv::Mat textured_map(int seed) {
  cv::RNG rng(seed);
  cv::Mat m(600, 600, CV_32F);
  rng.fill(m, cv::RNG::UNIFORM, 0, 1);
  cv::GaussianBlur(m, m, cv::Size(), 6);
  cv::normalize(m, m, 40, 200, cv::NORM_MINMAX);
  cv::Mat out;
  m.convertTo(out, CV_8U);
  for (int k = 0; k < 25; ++k) {
    const cv::Point a(rng.uniform(0, 600), rng.uniform(0, 600));
    const cv::Point b = a + cv::Point(rng.uniform(20, 120), rng.uniform(20, 120));
    cv::rectangle(out, a, b, cv::Scalar(rng.uniform(30, 230)), cv::FILLED);
  }
  for (int k = 0; k < 6; ++k)
    cv::line(out, cv::Point(rng.uniform(0, 600), 0), cv::Point(rng.uniform(0, 600), 599), cv::Scalar(250), 3);
  return out;
}

// Frame px -> map px: a 200 x 200 frame centred on `centre`, rotated by `deg`, at `scale`.
cv::Matx33d placement(cv::Point2d centre, double deg, double scale) {
  const double a = deg * M_PI / 180, c = scale * std::cos(a), s = scale * std::sin(a);
  const cv::Matx33d to_centre(1, 0, -99.5, 0, 1, -99.5, 0, 0, 1);
  return cv::Matx33d(c, -s, centre.x, s, c, centre.y, 0, 0, 1) * to_centre;
}

cv::Mat frame_of(const cv::Mat& map, const cv::Matx33d& frame_to_map) {
  cv::Mat f;
  cv::warpPerspective(map, f, frame_to_map, cv::Size(200, 200), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
  return f;
}

cv::Matx33d shifted(const cv::Matx33d& H, cv::Point2d d) { return H * cv::Matx33d(1, 0, -d.x, 0, 1, -d.y, 0, 0, 1); }

TEST(GradientAlignment, FindsTheShiftOfAFrameOffItsModel) {
  const cv::Mat map = textured_map(1);
  const cv::Matx33d truth = placement({300, 310}, 35, 1.1);
  const cv::Mat frame = frame_of(map, truth);
  // The model puts every frame point (5, -3) px off: the frame is best placed 5 px right, 3 up.
  const GradientAlignment a = gradient_alignment(frame, {}, map, {}, shifted(truth, {5, -3}));
  ASSERT_TRUE(a.ok);
  EXPECT_NEAR(a.shift_px.x, 5, 1);
  EXPECT_NEAR(a.shift_px.y, -3, 1);
  EXPECT_GT(a.margin_z, 5);
  EXPECT_GT(a.z, a.margin_z);
}

TEST(GradientAlignment, AContrastReversalStillAligns) {
  const cv::Mat map = textured_map(2);
  const cv::Matx33d truth = placement({280, 300}, -60, 0.9);
  cv::Mat frame = 255 - frame_of(map, truth);  // another season: dark where it was bright
  const GradientAlignment a = gradient_alignment(frame, {}, map, {}, truth);
  ASSERT_TRUE(a.ok);
  EXPECT_LE(std::hypot(a.shift_px.x, a.shift_px.y), 1);
  EXPECT_GT(a.margin_z, 5);
}

TEST(GradientAlignment, AWrongPlaceHasNoMargin) {
  const cv::Mat map = textured_map(3);
  const cv::Mat frame = frame_of(map, placement({170, 170}, 10, 1));
  for (const cv::Point2d wrong : {cv::Point2d(430, 430), cv::Point2d(430, 170), cv::Point2d(170, 430)}) {
    const GradientAlignment a = gradient_alignment(frame, {}, map, {}, placement(wrong, 10, 1));
    ASSERT_TRUE(a.ok);
    EXPECT_LT(a.margin_z, 3) << "at " << wrong;
  }
}

TEST(GradientAlignment, ALoneStraightEdgePinsNothingAlongIt) {
  // A field edge and nothing else: across it the frame is placed to the pixel, along it not
  // at all. The peak stands above the mean (z), but no better than shifted along the edge (margin).
  // Each image has its own sensor noise.
  cv::Mat clean(600, 600, CV_8U, cv::Scalar(60));
  clean(cv::Rect(300, 0, 300, 600)).setTo(180);
  auto noisy = [](const cv::Mat& m, int seed) {
    cv::theRNG().state = seed;
    cv::Mat n(m.size(), CV_16S), out;
    cv::randn(n, 0, 3);
    cv::add(m, n, out, cv::noArray(), CV_8U);
    return out;
  };
  const cv::Mat map = noisy(clean, 1);
  const cv::Matx33d truth = placement({300, 300}, 20, 1);
  const GradientAlignment a = gradient_alignment(noisy(frame_of(clean, truth), 2), {}, map, {}, truth);
  ASSERT_TRUE(a.ok);
  EXPECT_GT(a.z, a.margin_z + 3) << "margin " << a.margin_z;
  EXPECT_LT(a.margin_z, 1);
}

TEST(GradientAlignment, PixelsOffEitherImageDoNotCount) {
  const cv::Mat map = textured_map(4);
  const cv::Matx33d truth = placement({300, 300}, 0, 1);
  cv::Mat frame = frame_of(map, truth);
  cv::Mat frame_valid(frame.size(), CV_8U, cv::Scalar(255));
  frame_valid(cv::Rect(0, 0, 200, 100)).setTo(0);  // the top half is a black border
  frame(cv::Rect(0, 0, 200, 100)).setTo(0);
  const GradientAlignment half = gradient_alignment(frame, frame_valid, map, {}, truth);
  const GradientAlignment whole = gradient_alignment(frame_of(map, truth), {}, map, {}, truth);
  ASSERT_TRUE(half.ok && whole.ok);
  EXPECT_LT(half.pixels, 0.6 * whole.pixels);
  EXPECT_LE(std::hypot(half.shift_px.x, half.shift_px.y), 1);  // the border's edge does not pull it
  // A map with no data there: nothing to judge.
  EXPECT_FALSE(gradient_alignment(frame, frame_valid, map, cv::Mat(map.size(), CV_8U, cv::Scalar(0)), truth).ok);
}

}  // namespace
}  // namespace skyfix
