// A drone in a motion-capture cage over upward-looking ground cameras (the ground stereo
// tracker paper, docs/references.md), as what the tracker sees: each camera's detections of the drone at its own
// frame times, and the motion-capture truth. Geometry only; no images are rendered.
//
//   CageSim s = simulate_cage(CageOptions{});       // 2 fisheye cameras 0.72 m apart, 120 s
//   s.frames[k]: camera, its clock's time, true time, pixel (NaN: occluded or out of view)
//   s.position(t): the truth at any time; s.mocap_t / mocap_p: the 120 Hz samples
//
// World frame: x east, y north, z up, the floor at z = 0 and the cage centred on the cameras.
// Each camera lies on the floor looking straight up (its x east, y north, z up). The drone
// flies a smooth random path (sums of slow sines) inside the cage, `margin_m` from the walls.
// Camera frames: `camera_hz` (or the camera's own `rates_hz`) on the camera's clock, which runs `clock_offset_s` ahead of the
// truth's, each frame's true time jittered by `jitter_s` (1-sigma). Detections get `noise_px`
// (1-sigma per axis). `occlusions` hide the drone from one camera for a time span.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <vector>

#include "skyfix/sensors/camera/camera_model.h"

namespace skyfix::sim {

struct CageOcclusion {
  int camera = 0;
  double start_s = 0, end_s = 0;  // true time
};

struct CageOptions {
  Eigen::Vector3d size_m = {3, 3, 2};
  double margin_m = 0.3;
  double duration_s = 120;
  double mocap_hz = 120;
  double camera_hz = 30;
  std::vector<double> rates_hz;  // per camera (a mix of frame rates); missing entries camera_hz
  double baseline_m = 0.72;  // cameras at x = -b/2, +b/2 (two), or spread on x
  int cameras = 2;
  int width = 1280, height = 960;
  double focal_px = 360;  // Kannala–Brandt, 1.7 rad half field
  std::vector<double> distortion = {0.02, -0.005, 0.001, 0};
  std::vector<double> clock_offset_s = {0, 0.0137};  // per camera; missing entries 0
  double jitter_s = 0.001;
  double noise_px = 1.0;
  std::vector<CageOcclusion> occlusions;
  unsigned seed = 1;
};

struct CageCamera {
  std::shared_ptr<const CameraModel> model;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_world_camera = Eigen::Quaterniond::Identity();  // identity: looking up, image right = x
};

struct CageFrame {
  int camera = 0;
  double t_s = 0;       // on the camera's clock
  double true_t_s = 0;  // when it was exposed
  Eigen::Vector2d pixel = Eigen::Vector2d::Constant(NAN);
  bool occluded = false;  // by one of `occlusions`
};

struct CageSim;
// The cameras built from `o` (width, height, focal_px, distortion, baseline_m), or `cameras`
// when given (a rig file's: load_rig_cameras and load_rig_poses), in place of them.
CageSim simulate_cage(const CageOptions& o, const std::vector<CageCamera>& cameras = {});

struct CageSim {
  CageOptions options;
  std::vector<CageCamera> cameras;
  std::vector<CageFrame> frames;  // every camera's frames, in true-time order
  std::vector<double> mocap_t;
  std::vector<Eigen::Vector3d> mocap_p;
  Eigen::Vector3d position(double t_s) const;  // the path itself
 private:
  friend CageSim simulate_cage(const CageOptions& o, const std::vector<CageCamera>& cameras);
  std::vector<Eigen::Vector3d> amp_, freq_, phase_;
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero(), half_ = Eigen::Vector3d::Zero();
};

}  // namespace skyfix::sim
