// Ground scale: bring a camera frame to the map's ground resolution before features are
// extracted, so that a frame meets the map at the scale the map was cut at.
//
//   GroundScaleOptions o;  o.map_gsd_m = 0.3;                    // the map's metres per pixel
//   GroundScale g = choose_ground_scale({1600, 900}, 889, 40, o);  // focal 889 px, 40 m up
//   // g.factor = 0.15: resize the frame by it; g.gsd_m = 0.3
//
// The frame's ground sample distance at the nadir of a downward camera is height / focal
// (metres per pixel; pinhole, flat ground). The frame is resized by
//   factor = (height / focal) * oversample / map_gsd_m,
// never enlarged (factor <= 1) and never below `min_size_px` on its longer side. Matching
// parameters (inlier threshold, guided radius, tile size) are then in map pixels, so one
// default serves 0.1 m and 5 m maps (docs/localization.md, "Scale").
//
// Without a focal length or a height the scale is unknown: the frame is brought to at most
// `max_size_px` and extractors are asked for an octave pyramid of `pyramid_levels` levels
// (Image::scale_levels); the tile matcher then searches the levels (a scale search).
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <string>

#include "skyfix/core/params/params.h"

namespace skyfix {

struct GroundScaleOptions {
  double map_gsd_m = 0;       // target ground resolution (metres per map pixel); 0: none (frames pass unscaled)
  double oversample = 1.5;    // frame pixels per map pixel after scaling (1: the map's resolution)
  int min_size_px = 160;      // the longer side is never brought below this
  int max_size_px = 1600;     // unknown scale: the longer side is brought to at most this
  int pyramid_levels = 4;     // unknown scale: octave levels searched (including the frame itself)

  template <class O>
  static void declare_fields(Schema<O>& s);
  static void declare(Schema<GroundScaleOptions>& s) { declare_fields(s); }
};

struct GroundScale {
  double factor = 1;      // resize the frame by this
  double gsd_m = 0;       // ground metres per pixel after resizing (0: unknown)
  int scale_levels = 0;   // octave levels to extract (0: the scale is known)
  std::string reason;     // why the scale is unknown, or how it was chosen
};

// focal_px and height_m <= 0 (or not finite) mean unknown.
GroundScale choose_ground_scale(cv::Size frame, double focal_px, double height_m, const GroundScaleOptions& o);

// The ground resolution (metres per pixel) of a map: a tile database (its tiles' median), a
// GeoTIFF or an aero-vloc map_metadata.txt (the first raster's). Throws Error naming the file.
double map_ground_resolution_m(const std::filesystem::path& map);

template <class O>
void GroundScaleOptions::declare_fields(Schema<O>& s) {
  using T = GroundScaleOptions;
  s.template param<double>("oversample", &T::oversample)
      .range(0.25, 8)
      .doc("frame pixels per map pixel after scaling (1: the frame at the map's ground resolution; 1.5: a little "
           "finer, keeping detail the map's pixels average over, within SIFT's scale invariance)");
  s.template param<int>("min_size_px", &T::min_size_px).range(32, 100000).unit("px").doc("the frame's longer side is never brought below this");
  s.template param<int>("max_size_px", &T::max_size_px)
      .range(32, 100000)
      .unit("px")
      .doc("when the scale is unknown (no focal length or height): the frame's longer side is brought to at most this");
  s.template param<int>("pyramid_levels", &T::pyramid_levels)
      .range(1, 8)
      .doc("when the scale is unknown: octave levels the extractor and the tile matcher search (1: none)");
}

}  // namespace skyfix
