// A simulated flight over ground cameras (sensors/sim/cage.h) written as a multi-camera data set
// in the upstream layout (sensors/io/multiview_dataset.h), with the truth: what the multi-camera
// reconstruction (multiview.h) is tested on when the answer must be known.
//
//   CageSim sim = simulate_cage(options, cameras);        // e.g. configs/rigs/field7.toml
//   CageDatasetSummary s = write_cage_dataset(sim, names, "out/field7", {});
//
// Written:
//   cameras.txt                          "NAME - sim_NAME" per camera
//   calibration/sim_NAME/sim_NAME.json   K-matrix, distCoeff, fps, resolution (and
//                                        "distortion_model": "fisheye" for Kannala-Brandt lenses)
//   detections/NAME.txt                  "frame x y" per frame from 1, "0 0" where nothing was found
//   trajectory/rtk.txt                   the truth, "t E N U" at `track_hz` (4 columns: time stamps)
//   camera-locations/campos.txt          the camera centres, when `survey`
//   sync_alpha.csv, sync_beta.csv        the true sync of every pair (frame i of the row camera is
//                                        frame alpha i + beta of the column camera)
//   truth/cameras.csv                    name, centre, q_world_camera, fps, clock offset
//
// Labels: `render` draws every frame (cage_render.h) and runs the blob detector
// (blob_detector.h) on it, as a ground station would; otherwise the geometric detections of the
// simulation (the true projection with its noise_px). The summary compares the labels with the
// true projection of the drone's centre.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "skyfix/estimators/ground/blob_detector.h"
#include "skyfix/sensors/sim/cage.h"
#include "skyfix/sensors/sim/cage_render.h"

namespace skyfix {

struct CageDatasetOptions {
  bool render = true;
  sim::CageSceneOptions scene;
  BlobDetectorOptions detector;
  bool survey = false;
  double track_hz = 10;
  std::function<void(const std::string&)> progress;  // one line per camera
};

struct CageDatasetCamera {
  std::string name;
  double fps = 0;
  int frames = 0, labelled = 0;  // frames written, frames with a label
  int in_view = 0;               // frames where the drone is in the image (truth)
  double label_error_median_px = NAN, label_error_p99_px = NAN;  // against the true projection
  int wrong_labels = 0;          // labels more than 10 px from it (or where it is not in view)
};

struct CageDatasetSummary {
  std::vector<CageDatasetCamera> cameras;
};

// Throws Error when `names` does not match the cameras, or a file cannot be written.
CageDatasetSummary write_cage_dataset(const sim::CageSim& sim, const std::vector<std::string>& names,
                                      const std::filesystem::path& dir, const CageDatasetOptions& o = {});

}  // namespace skyfix
