// The GNSS-denied flight report (`skyfix report`, `make demo`): how far the fused position was
// from the truth, over the whole flight and while GNSS was lost or spoofed; how far GNSS alone
// was during the spoof; when the fusion flagged GNSS; how many frames visual GPS localized. And
// one picture: truth, GNSS and the fused track over the map.
//
// Inputs are what the pipelines write: the dataset's truth.csv and manifest (its [dataset.gnss]
// windows), csv_sink files of the fused PoseEstimate, of the GnssFix stream and of the visual
// GPS fixes.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "skyfix/estimators/evaluation/trajectory.h"

namespace skyfix {

class GeoRaster;

struct FlightReportInputs {
  std::filesystem::path dataset;            // a `skyfix simulate` folder: truth.csv, manifest.toml, world.tif
  std::filesystem::path fused, gnss, vgps;  // csv_sink files; gnss and vgps may be empty
};

struct ErrorStats {
  int samples = 0;
  double p50_m = NAN, p95_m = NAN, max_m = NAN;
};

struct FlightReport {
  TrajectoryMetrics fused;                                     // the whole flight
  ErrorStats fused_denied, fused_spoof;                        // while GNSS was lost or spoofed; while spoofed
  ErrorStats gnss_spoof, gnss_clean;                           // GNSS alone while spoofed; outside outages and spoofs
  std::vector<std::pair<double, double>> outages_s, spoofs_s;  // windows, seconds after the start
  std::vector<std::pair<double, double>> flagged_s;            // when the fused pose said GNSS was flagged
  double duration_s = 0;
  int vgps_frames = 0, vgps_ok = 0;                          // visual GPS attempts and ok fixes
  std::vector<Eigen::Vector2d> truth_en, gnss_en, fused_en;  // UTM, for the picture
  std::vector<char> gnss_spoofed;                            // per gnss_en: inside a spoof window
  int utm_zone = 0;
};

// Throws Error naming the file that cannot be read.
FlightReport make_flight_report(const FlightReportInputs& in);
// The ten-second summary.
std::string to_text(const FlightReport& r);
std::string to_json(const FlightReport& r);
// Truth (green), GNSS (orange; red while spoofed), fused (blue) over `map` (or white), with a
// legend and a scale bar; about size_px on the long side.
cv::Mat plot_flight(const FlightReport& r, const GeoRaster* map, int size_px = 1400);

}  // namespace skyfix
