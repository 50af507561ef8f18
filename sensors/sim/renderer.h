// Renders what a downward camera sees of a map raster: exact geometry, then optional
// photometric change, motion blur and noise.
//
// The ground is the map's plane (z = 0 in the local ENU frame whose origin is the map
// centre), or a terrain (a Dem on the map's grid; z = its height - the plane's ellipsoidal
// height): the map is then a true orthophoto of that relief, and every pixel's ray is
// intersected with it (true parallax). An undistorted pinhole camera over flat ground renders
// by one homography (warpPerspective); anything else by per-pixel rays (remap).
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <memory>

#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/map/dem.h"
#include "skyfix/sensors/map/geo_raster.h"
#include "skyfix/sensors/sim/rng.h"

namespace skyfix::sim {

struct CameraPose {
  Eigen::Quaterniond q_world_camera = Eigen::Quaterniond::Identity();  // ENU <- camera (x right, y down, z optical)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();                   // ENU metres, origin at the map centre
};

struct Photometry {
  double gain = 1, offset = 0;     // out = gain * in + offset
  double noise_sigma = 0;          // Gaussian noise, grey levels
  Eigen::Vector2d blur_px{0, 0};   // motion during the exposure, in image pixels (0: none)
};

class Renderer {
 public:
  // `terrain` (optional; its CRS the map's) with `plane_alt_m`, the ellipsoidal height of z = 0.
  Renderer(std::shared_ptr<const GeoRaster> map, std::shared_ptr<const CameraModel> camera,
           std::shared_ptr<const Dem> terrain = nullptr, double plane_alt_m = 0);

  // The geometric image (no photometry). Pixels that see no map are 0.
  cv::Mat render(const CameraPose& pose) const;
  // With photometry; noise is drawn from `rng` (deterministic per seed).
  cv::Mat render(const CameraPose& pose, const Photometry& photometry, Rng& rng) const;

  // Where a ground point (ENU, z = 0) appears in the image; nullopt when behind or outside.
  std::optional<Eigen::Vector2d> project(const CameraPose& pose, const Eigen::Vector3d& world) const;
  // Where the camera ray through image pixel `px` meets the ground (ENU); nullopt when it misses.
  std::optional<Eigen::Vector3d> ground_point(const CameraPose& pose, const Eigen::Vector2d& px) const;
  // The ground's height (ENU z) under a point: 0 on flat ground; nullopt off the terrain.
  std::optional<double> ground_z(const Eigen::Vector2d& en) const;
  bool flat() const { return !terrain_; }
  // ENU of a map pixel and back (z = 0).
  Eigen::Vector3d map_pixel_to_world(const Eigen::Vector2d& px) const;
  Eigen::Vector2d world_to_map_pixel(const Eigen::Vector3d& w) const;

 private:
  std::shared_ptr<const GeoRaster> map_;
  std::shared_ptr<const CameraModel> camera_;
  bool homography_ok_;
  cv::Mat rays_;  // CV_64FC3: unit ray per pixel (for remap rendering)
  std::shared_ptr<const Dem> terrain_;  // null: flat
  double plane_alt_m_ = 0;
  // Where the ray from `origin` along `dir` (ENU) meets the ground.
  std::optional<Eigen::Vector3d> hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;
  Eigen::Vector2d center_crs_;
};

// The simulated camera's mount (defined with the camera models, where rig files read it).
using skyfix::downward_camera_mount;

}  // namespace skyfix::sim
