// Trajectory accuracy against ground truth, for `skyfix eval`: absolute trajectory error
// (ATE), relative pose error over fixed path lengths (RPE), drift as a percentage of the
// distance travelled, and error percentiles.
//
// Both trajectories are CSV files with timestamp_ns and lat, lon (alt_m optional): what
// csv_sink writes for PoseEstimate streams and what `skyfix simulate` writes as truth.csv; or
// both with x_m, y_m (z_m optional) in one local metric frame: csv_sink of Track3D streams (the
// ground tracker's points and tracks, cage_sim's truth). Rows whose status column is set and
// neither "ok" nor "measured", or whose position is empty, are skipped. Truth is interpolated linearly at each estimate's timestamp; estimates outside the
// truth's time span are skipped. Positions are compared in UTM (the truth's first zone).
//
// Definitions (horizontal unless stated):
//   e_i           = est_i - truth_i (E, N);  d_i = path length of the truth up to sample i
//   ATE RMSE      = sqrt(mean |e_i|^2), no alignment (both are georeferenced)
//   drift %       = 100 |e_last - e_first| / d_last: error gained per distance travelled,
//                   independent of the starting error (the anchor's GNSS error)
//   max drift %   = max over d_i >= min_drift_distance_m of 100 |e_i - e_first| / d_i
//   vertical 3-sigma = share of samples with |dz_i| <= 3 std_up_m_i (estimates with std_up_m)
//   RPE           = |(est_j - est_i) - (truth_j - truth_i)| for each i and the first j with
//                   d_j - d_i >= segment_m; reported as RMSE and mean % of the segment
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "skyfix/core/base/time.h"

namespace skyfix {

class GeoRaster;

struct TrajectorySample {
  Timestamp t = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  // UTM easting, northing (m), height (NaN when absent)
  double sigma_up_m = NAN;                      // the estimate's stated vertical 1-sigma (std_up_m), when given
};

// Reads a trajectory CSV (see above). `zone`: 0 picks the first row's zone and returns it;
// a local x_m, y_m file sets it to kLocalFrame. Throws Error when a file's frame differs
// from `zone`'s (one lat/lon, the other local).
constexpr int kLocalFrame = -1;
std::vector<TrajectorySample> read_trajectory_csv(const std::filesystem::path& file, int& zone);

struct TrajectoryMetrics {
  int samples = 0, skipped = 0;
  double duration_s = 0, distance_m = 0;
  double ate_rmse_m = NAN, vertical_rmse_m = NAN;
  // The share of samples with a stated vertical sigma whose height error is within 3 of them
  // (honesty of the vertical covariance: ~99.7% for a Gaussian that is right); NaN without sigmas.
  double vertical_within_3sigma = NAN;
  int vertical_sigma_samples = 0;
  double p50_m = NAN, p90_m = NAN, p95_m = NAN, p99_m = NAN, max_m = NAN;
  double drift_pct = NAN, max_drift_pct = NAN, final_error_m = NAN;
  double segment_m = 100, rpe_rmse_m = NAN, rpe_mean_pct = NAN;
  int rpe_segments = 0;
  std::vector<Timestamp> times;               // per matched sample
  std::vector<double> errors_m, distances_m;  // per matched sample
  std::vector<Eigen::Vector2d> estimate_en, truth_en;
};

TrajectoryMetrics evaluate_trajectory(const std::vector<TrajectorySample>& truth,
                                      const std::vector<TrajectorySample>& estimate, double segment_m = 100,
                                      double min_drift_distance_m = 200);

std::string to_json(const TrajectoryMetrics& m);
// Per matched sample: timestamp_ns, distance_m, error_east_m, error_north_m, error_m.
void write_errors_csv(const TrajectoryMetrics& m, const std::filesystem::path& file);
// A few lines for a terminal.
std::string to_text(const TrajectoryMetrics& m);

// Estimate (red) against truth (green) in map coordinates, over `map` when given (a georeferenced
// raster in the same UTM zone), else on white; with a scale bar. About `size_px` on the long side.
cv::Mat plot_trajectory(const TrajectoryMetrics& m, const GeoRaster* map = nullptr, int size_px = 1200);

// The drawing under plot_trajectory: polylines in UTM metres (east, north), in order, over `map`
// or white, framed to fit them all, with legend lines top left and a scale bar.
struct PlotTrack {
  std::vector<Eigen::Vector2d> en;
  cv::Scalar color;  // BGR
  int width = 2;
};
struct PlotLegend {
  std::string text;
  cv::Scalar color;
  bool bold = false;
};
cv::Mat plot_tracks(const std::vector<PlotTrack>& tracks, const std::vector<PlotLegend>& legend, const GeoRaster* map,
                    int size_px);

// A plot's frame: east/north metres in [lo, hi] drawn `scale` px per metre, north up.
struct PlotFrame {
  Eigen::Vector2d lo, hi;
  double scale = 1;
  cv::Size size;
  cv::Point2d to_px(const Eigen::Vector2d& en) const {
    return cv::Point2d((en.x() - lo.x()) * scale, (hi.y() - en.y()) * scale);
  }
};
// The frame of points spanning [lo, hi], `margin_m` added on every side, about `size_px` on its
// long side (at least 64 px on each).
PlotFrame plot_frame(Eigen::Vector2d lo, Eigen::Vector2d hi, double margin_m, int size_px);
// The plot's canvas: `map` resampled into the frame and lightened (pixel x keep + add, so the
// lines read over it), or white without a map.
cv::Mat plot_canvas(const PlotFrame& f, const GeoRaster* map, double keep, double add);
// A round-numbered scale bar at the bottom left.
void draw_scale_bar(cv::Mat& img, const PlotFrame& f);

// Linear-interpolated quantile q in [0, 1] of v; NaN when empty.
double percentile(std::vector<double> v, double q);

}  // namespace skyfix
