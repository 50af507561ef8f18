// A multi-camera drone-tracking data set in the upstream layout of drone-tracking-datasets
// (Albl et al., arXiv:2003.04784; ../shared/data/drone-tracking/README.md):
//
//   DIR/cameras.txt                   "cam0 - gopro3", one camera per line: id and device
//   DIR/detections/<id>.txt           a header line, then "frame x y" per video frame (frame from 1;
//                                     "0 0" = not seen)
//   DIR/trajectory/rtk.txt            optional reference track "E N U" per row ('#' comments), or
//                                     "t E N U" (4 columns: time stamps in seconds, on any clock)
//   DIR/camera-locations/campos.txt   optional surveyed camera centres "X Y Z", one row per camera (in
//                                     cameras.txt order, says upstream; the reconstruction checks)
//   DIR/sync_alpha.csv, sync_beta.csv optional true sync: frame i of row camera r is frame
//                                     alpha[r][c] * i + beta[r][c] of column camera c
//   CALIB/<device>/<device>*.json     intrinsics (K-matrix, distCoeff, fps, resolution)
//
//   MultiviewDataset d = read_multiview_dataset("data/dataset3");
//   d.cameras[0].camera->unproject(d.cameras[0].pixels[k])   // frame first_frame + k
//
// The calibration folder is the first of CALIB (when given), DIR/calibration and
// DIR/../calibration. A device with several files (mate10_1.json, mate10_2.json) takes the first
// whose resolution holds every label, in name order; `calibration_file` names which one.
// Nothing about one data set is assumed: any number of cameras, any devices.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "skyfix/sensors/camera/camera_model.h"

namespace skyfix {

struct MultiviewCamera {
  std::string id, device;
  std::filesystem::path calibration_file;
  std::shared_ptr<const CameraModel> camera;
  double fps = 0;                       // nominal frame rate from the calibration (0: not given)
  int first_frame = 1;                  // frame number of pixels[0]
  std::vector<Eigen::Vector2d> pixels;  // one per frame; NaN where the drone is not seen
  int repeated_rows = 0;                // label rows skipped: their frame came before
  int seen() const;                     // frames with a detection
};

struct MultiviewDataset {
  std::filesystem::path dir;
  std::vector<MultiviewCamera> cameras;
  std::vector<Eigen::Vector3d> reference_track;   // rtk.txt, empty when absent
  std::vector<double> reference_times_s;          // its time stamps (4 columns), empty when it has none
  std::vector<Eigen::Vector3d> surveyed_centres;  // campos.txt, empty when absent
  // sync_alpha/beta.csv as [reference camera][camera], by index into `cameras`; empty when absent.
  std::vector<std::vector<double>> sync_alpha, sync_beta;
};

// Throws Error "file:line: ..." for a missing cameras.txt or labels file, a malformed row, a
// device without a calibration (naming the folders searched), or two cameras with the same
// labels frame for frame (a copied file).
MultiviewDataset read_multiview_dataset(const std::filesystem::path& dir,
                                        const std::filesystem::path& calibration_dir = {});

// A reference track: rows of 3 numbers (E N U) or 4 (t E N U, t increasing); '#' comments and a
// header line are skipped. Throws Error "file:line: ..." for another column count, a row unlike
// the first, or a time that does not increase.
void read_reference_track(const std::filesystem::path& file, std::vector<Eigen::Vector3d>* track,
                          std::vector<double>* times_s);

// One labels file: "frame x y" rows after a header; frames not listed and "0 0" become NaN.
// Returns the pixels from frame `first_frame` on. A row whose frame was already given (dataset
// 3's cam2 repeats frame 12770) is skipped and counted in `repeated`; a seen label fills an unseen one.
std::vector<Eigen::Vector2d> read_frame_labels(const std::filesystem::path& file, int* first_frame,
                                               int* repeated = nullptr);

}  // namespace skyfix
