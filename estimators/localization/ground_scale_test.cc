// Choosing a frame's scale from its focal length and height.
#include "skyfix/estimators/localization/ground_scale.h"

#include <gtest/gtest.h>

namespace skyfix {

TEST(GroundScale, BrightonBeachPhotosComeToTheOrthophotosResolution) {
  // 1600 px DJI frames, f = 889 px, 40 m up: 4.5 cm/px; the ODM orthophoto is 0.30 m/px.
  GroundScaleOptions o;
  o.map_gsd_m = 0.2998;
  o.oversample = 1;
  const GroundScale g = choose_ground_scale({1600, 900}, 889, 40, o);
  EXPECT_NEAR(g.factor, 40.0 / 889 / 0.2998, 1e-12);
  EXPECT_NEAR(g.gsd_m, 0.2998, 1e-9);
  EXPECT_EQ(g.scale_levels, 0);
  o.oversample = GroundScaleOptions{}.oversample;  // the default: 1.5 frame pixels per map pixel
  EXPECT_NEAR(choose_ground_scale({1600, 900}, 889, 40, o).gsd_m, 0.2998 / 1.5, 1e-9);
}

TEST(GroundScale, NeverEnlargesAndHoldsTheSmallestSize) {
  GroundScaleOptions o;
  o.map_gsd_m = 0.1;
  const GroundScale coarse = choose_ground_scale({640, 480}, 500, 200, o);  // 0.4 m/px: coarser than the map
  EXPECT_EQ(coarse.factor, 1);
  EXPECT_NEAR(coarse.gsd_m, 0.4, 1e-12);
  o.map_gsd_m = 50;  // a 5 cm frame against a 50 m map: 0.1% would leave nothing to match
  const GroundScale tiny = choose_ground_scale({1600, 900}, 1000, 50, o);
  EXPECT_NEAR(tiny.factor * 1600, o.min_size_px, 1e-9);
}

TEST(GroundScale, UnknownScaleAsksForAPyramidBelowTheSizeCap) {
  GroundScaleOptions o;
  o.map_gsd_m = 0.34;
  const GroundScale g = choose_ground_scale({4004, 2662}, 0, 0, o);  // aero-vloc: no EXIF
  EXPECT_EQ(g.scale_levels, o.pyramid_levels);
  EXPECT_NEAR(g.factor * 4004, o.max_size_px, 1e-9);
  EXPECT_EQ(g.gsd_m, 0);
  EXPECT_EQ(choose_ground_scale({4004, 2662}, 1000, 0, o).reason, "no height");
  EXPECT_EQ(choose_ground_scale({4004, 2662}, 0, 100, o).reason, "no focal length");
}

}  // namespace skyfix
