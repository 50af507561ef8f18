// The multi-camera reconstruction of a data set in the upstream layout (multiview_dataset.h),
// end to end: sync, poses and trajectory (multiview.h), with the surveyed camera centres or
// without, aligned to the reference track when there is one (curve_alignment.h), and written
// as a trajectory CSV and a JSON report beside it. What `multiview_reconstruction` runs.
#pragma once

#include <filesystem>
#include <string>

#include "skyfix/estimators/evaluation/curve_alignment.h"
#include "skyfix/estimators/ground/multiview.h"
#include "skyfix/sensors/io/multiview_dataset.h"

namespace skyfix {

struct MultiviewJobOptions {
  MultiviewOptions reconstruction;       // its surveyed_centres are set from `surveyed`
  std::string surveyed = "auto";         // auto: campos.txt when present; on: required; off: never
  std::string reference;                 // camera id; "": the one with the most detections
  bool align = true;                     // to the data set's reference track, when it has one
};

struct MultiviewJobResult {
  MultiviewResult reconstruction;
  bool surveyed = false;  // the surveyed centres were used
  bool aligned = false;   // the points are in the reference track's frame
  CurveAlignment alignment;
  // With time stamps on the reference track: the error at the same time (then `points` and the
  // alignment's distances are under its transform). timed.ok false and why "" when not tried.
  TimedAlignment timed;
  // Not empty: the result is degenerate and must not be reported as a measurement (which check,
  // and its figures). The outputs are still written, so that it can be looked at.
  std::string refused;
  std::vector<Eigen::Vector3d> points;   // in the reference track's frame when aligned
  std::vector<double> surveyed_error_m;  // per camera: |centre - its survey row| after adjustment (NaN: none)
  double seconds = 0;
};

// Throws Error when `surveyed = "on"` and the data set has no campos.txt, or when the
// reconstruction fails (multiview.h). An alignment that is degenerate (curve_alignment.h: a scale
// outside 0.5-2 for a metric reconstruction, a spread far from the track's, a single point) is
// returned with `refused` set.
MultiviewJobResult run_multiview_job(const MultiviewDataset& d, const MultiviewJobOptions& o);

// How far an estimated sync is from a table's, in frames of the camera: at the middle of the
// frames where it sees the object, and the larger of the two ends (a rate difference grows;
// dataset 3's tables round alpha to 4 decimals, up to a frame at the ends of a long video).
struct SyncTableError {
  double middle = NAN, max = NAN;
};
SyncTableError sync_table_error(const MultiviewCamera& c, const SyncEstimate& s, double table_alpha, double table_beta);

// frame, time_s, east_m, north_m, up_m, distance_m (to the reference track; empty when not aligned).
void write_multiview_trajectory(const std::filesystem::path& csv, const MultiviewJobResult& r);
// A top view: the reference track, the reconstruction coloured by its distance to it, the cameras.
void write_multiview_picture(const std::filesystem::path& png, const MultiviewDataset& d, const MultiviewJobResult& r);
// Sync per camera (with the data set's tables and the error in frames when it has them), poses,
// reprojection errors, and the distance to the reference track: median, mean, p90, max.
std::string multiview_report_json(const MultiviewDataset& d, const MultiviewJobResult& r);

}  // namespace skyfix
