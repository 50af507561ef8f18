#include "skyfix/sensors/sim/cage.h"

#include <gtest/gtest.h>

namespace skyfix::sim {
namespace {

TEST(Cage, ThePathStaysInsideTheCageAndTheCamerasSeeItMostOfTheTime) {
  CageOptions o;
  o.duration_s = 60;
  const CageSim s = simulate_cage(o);
  ASSERT_EQ(s.cameras.size(), 2u);
  EXPECT_NEAR((s.cameras[1].centre - s.cameras[0].centre).norm(), 0.72, 1e-12);
  EXPECT_EQ(s.mocap_t.size(), 60u * 120 + 1);
  for (const auto& p : s.mocap_p) {
    EXPECT_LE(std::abs(p.x()), 1.5 - o.margin_m + 1e-9);
    EXPECT_LE(std::abs(p.y()), 1.5 - o.margin_m + 1e-9);
    EXPECT_GE(p.z(), o.margin_m);
    EXPECT_LE(p.z(), 2.0 - o.margin_m + 1e-9);
  }
  int seen = 0, frames = 0;
  for (const auto& f : s.frames) {
    ++frames;
    seen += std::isfinite(f.pixel.x());
    // The camera's clock runs its offset ahead of the truth's, within the jitter.
    EXPECT_NEAR(f.t_s - f.true_t_s, o.clock_offset_s[f.camera], 5 * o.jitter_s);
  }
  EXPECT_EQ(frames, 2 * (60 * 30 + 1));
  EXPECT_GT(seen, 0.95 * frames);
}

TEST(Cage, AnOcclusionHidesTheDroneFromOneCamera) {
  CageOptions o;
  o.duration_s = 10;
  o.occlusions = {{1, 4.0, 5.0}};
  const CageSim s = simulate_cage(o);
  for (const auto& f : s.frames) {
    const bool inside = f.true_t_s >= 4.0 && f.true_t_s < 5.0;
    if (f.camera == 1 && inside) {
      EXPECT_FALSE(std::isfinite(f.pixel.x()));
    }
    if (f.camera == 0 && inside) {
      EXPECT_TRUE(std::isfinite(f.pixel.x()));
    }
  }
}

}  // namespace
}  // namespace skyfix::sim
