// What a ground camera of the simulated cage (cage.h) sees: the sky overhead, clouds, the
// cage's structure, and the drone as a small dark body. 8-bit gray images for the detectors.
//
//   CageRenderer r(sim, camera, CageSceneOptions{});
//   cv::Mat img = r.render(frame);          // frame: one of sim.frames of that camera
//
// The scene, along each pixel's ray (the camera model's unproject, so any lens):
//   sky      a gradient from `sky_zenith` overhead to `sky_horizon` at the horizon;
//   clouds   a fractal noise layer on a plane `cloud_height_m` up (cover `cloud_cover`), lighter;
//   ground   below `horizon_deg` of elevation: trees and buildings, `ground_level`;
//   structure beams `beam_width_m` wide every `beam_spacing_m` on a grid `structure_height_m` up
//            over the cage, `structure_level`;
//   drone    a sphere of `drone_radius_m` at the true position at the frame's exposure time,
//            `drone_level`, edges anti-aliased by the ray's distance; absent when occluded.
// The light changes slowly (`light_drift`, relative, over `light_period_s`), and every pixel
// gets Gaussian noise (`noise_level`, gray levels). Pixels outside the lens's field are black.
// The background is rendered once; a frame costs a copy, the drone's few hundred pixels and
// the noise.
#pragma once

#include <opencv2/core.hpp>

#include "skyfix/sensors/sim/cage.h"

namespace skyfix::sim {

struct CageSceneOptions {
  double sky_zenith = 205, sky_horizon = 165;  // gray levels
  double cloud_cover = 0.35;                   // fraction of the sky
  double cloud_level = 235;
  double cloud_height_m = 800, cloud_scale_m = 400;
  double horizon_deg = 8;
  double ground_level = 60;
  double structure_height_m = 2.4, beam_spacing_m = 1.0, beam_width_m = 0.05, structure_half_m = 1.7;
  double structure_level = 80;
  double drone_radius_m = 0.12, drone_level = 40;
  double light_drift = 0.05, light_period_s = 47;
  double noise_level = 2;
  unsigned seed = 7;
};

class CageRenderer {
 public:
  CageRenderer(const CageSim& sim, int camera, const CageSceneOptions& o = {});
  cv::Mat render(const CageFrame& f) const;
  const cv::Mat& background() const { return background_; }  // CV_32F, before light and noise

 private:
  const CageSim& sim_;
  int camera_;
  CageSceneOptions o_;
  cv::Mat background_;  // CV_32F
  cv::Mat rays_;        // CV_32FC3: each pixel's unit ray in the world frame; 0 outside the field
};

}  // namespace skyfix::sim
