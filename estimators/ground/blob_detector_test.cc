// The blob detector on rendered cage images (sensors/sim/cage_render.h): the drone's centre
// against its true projection, through clouds, the structure overhead, a slow change of light
// and an occlusion.
#include "skyfix/estimators/ground/blob_detector.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "skyfix/core/base/diagnostics.h"

#include "skyfix/sensors/sim/cage_render.h"

namespace skyfix {
namespace {

sim::CageOptions small_cage() {
  sim::CageOptions o;
  o.width = 640, o.height = 480, o.focal_px = 180;
  o.duration_s = 12;
  o.noise_px = 0;
  o.occlusions = {{0, 6, 7}};
  return o;
}

TEST(BlobDetector, FindsTheRenderedDroneWithinAFractionOfAPixelAndNothingWhenItIsHidden) {
  const sim::CageSim s = sim::simulate_cage(small_cage());
  const sim::CageRenderer r(s, 0);
  BlobDetector d;
  std::vector<double> err;
  int frames = 0, visible = 0, found = 0, hidden = 0, found_hidden = 0;
  for (const auto& f : s.frames) {
    if (f.camera != 0) continue;
    const auto b = d.detect(r.render(f));
    if (++frames <= 3) continue;  // the warm-up
    const auto px = s.cameras[0].model->project(s.position(f.true_t_s) - s.cameras[0].centre);
    if (f.occluded) {
      ++hidden;
      found_hidden += b.has_value();
      continue;
    }
    if (!px || !s.cameras[0].model->contains(*px)) continue;
    ++visible;
    if (!b) continue;
    ++found;
    err.push_back(std::hypot(b->centre.x - px->x(), b->centre.y - px->y()));
  }
  ASSERT_GT(visible, 300);
  EXPECT_GE(found, visible * 0.99) << found << " of " << visible;
  EXPECT_EQ(found_hidden, 0) << "of " << hidden << " hidden frames";
  std::sort(err.begin(), err.end());
  const double median = err[err.size() / 2], p95 = err[err.size() * 95 / 100];
  std::printf(
      "blob detector: %d of %d visible frames found, %d of %d hidden; error median %.3f px, p95 %.3f px, "
      "max %.3f px\n",
      found, visible, found_hidden, hidden, median, p95, err.back());
  EXPECT_LT(median, 0.5) << "p95 " << p95 << " max " << err.back();
  EXPECT_LT(p95, 1.0) << "max " << err.back();
}

TEST(BlobDetector, RefusesAFrameOfAnotherSize) {
  BlobDetector d;
  d.detect(cv::Mat(48, 64, CV_8U, cv::Scalar(200)));
  EXPECT_THROW(d.detect(cv::Mat(40, 64, CV_8U, cv::Scalar(200))), Error);
  EXPECT_THROW(d.detect(cv::Mat()), Error);
}

}  // namespace
}  // namespace skyfix
