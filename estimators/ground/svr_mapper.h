// Pixels of a drone in two (or more) synchronized ground cameras straight to its 3D position,
// learned from motion capture: the ground stereo tracker paper's method. One epsilon-SVR per axis (RBF kernel,
// C = 1000, gamma = 1 on standardized inputs), trained and tested on the seed's 80/20 split.
//
//   SvrMapper m = SvrMapper::train(pixels, positions);    // pixels: 2 per camera, positions: m
//   Eigen::Vector3d p = m.predict(pixel_pair);
//   m.save("mapper.yml"); SvrMapper n = SvrMapper::load("mapper.yml");
//   MapperEvaluation e = evaluate_80_20(pixels, positions);  // e.rmse_m on the 20 % test split
//
// Inputs and outputs are standardized (zero mean, unit deviation per column) with the training
// set's statistics, which the model file keeps. epsilon is in standardized output units: 0.005
// is about 3 mm for a drone spread over a 3 x 3 x 2 m cage. cv::ml::SVM (libsvm's solver) is
// the implementation: a Debian package already linked, and its model file is plain YAML.
// No calibration is needed, but the mapping holds only for the cameras' poses and the volume it
// was trained in.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace cv::ml {
class SVM;
}

namespace skyfix {

struct SvrMapperOptions {
  double C = 1000;
  double gamma = 1;
  double epsilon = 0.005;
  // A grid over C in {10, 100, 1000, 10000} and gamma in {0.1, 0.3, 1, 3}, chosen by the RMSE
  // of a 5-fold cross-validation on the training set (the test split is never seen).
  bool grid_search = false;
};

class SvrMapper {
 public:
  // Throws Error for empty or mismatched inputs.
  static SvrMapper train(const std::vector<Eigen::VectorXd>& pixels, const std::vector<Eigen::Vector3d>& positions,
                         const SvrMapperOptions& o = {});
  Eigen::Vector3d predict(const Eigen::VectorXd& pixels) const;
  int inputs() const { return static_cast<int>(x_mean_.size()); }
  const SvrMapperOptions& options() const { return o_; }

  // YAML (cv::FileStorage): the options, the scaling, one SVM per axis. Throws Error.
  void save(const std::filesystem::path& file) const;
  static SvrMapper load(const std::filesystem::path& file);

 private:
  SvrMapperOptions o_;
  Eigen::VectorXd x_mean_, x_sd_;
  Eigen::Vector3d y_mean_ = Eigen::Vector3d::Zero(), y_sd_ = Eigen::Vector3d::Ones();
  std::shared_ptr<cv::ml::SVM> svr_[3];
};

struct MapperEvaluation {
  int train = 0, test = 0;
  double rmse_m = NAN;  // 3D, on the test split
  Eigen::Vector3d rmse_axis_m = Eigen::Vector3d::Constant(NAN);
  std::vector<std::size_t> test_indices;     // into the samples
  std::vector<Eigen::Vector3d> predictions;  // of the test samples
  SvrMapperOptions chosen;                   // after the grid search, when asked
};

// The seed's protocol: the samples shuffled with `seed`, the first 80 % train, the rest test.
// `progress`, when given, hears each grid cell's result and the start of the final training.
MapperEvaluation evaluate_80_20(const std::vector<Eigen::VectorXd>& pixels,
                                const std::vector<Eigen::Vector3d>& positions, const SvrMapperOptions& o = {},
                                unsigned seed = 1, SvrMapper* model = nullptr,
                                const std::function<void(const std::string&)>& progress = {});

// Training samples from two CSV files (what `skyfix train-mapper` reads):
//   pixels: a time column (time_s, t, timestamp_s, time; or timestamp_ns, as csv_sink writes)
//           and, per camera, a pair of columns NAME_x, NAME_y in header order (cam0_x, cam0_y,
//           cam1_x, cam1_y); one row per synchronized set. A camera whose columns are empty in
//           every row is left out (csv_sink of stereo_sync's PixelSet has four cameras' columns).
//   mocap:  time (as above) and x, y, z (or x_m, y_m, z_m), metres, at any rate.
// Each pixel row is paired with the motion capture interpolated at its time (linear, between
// samples at most `max_gap_s` apart). A row with an empty or non-finite pixel, or outside the
// motion capture, is skipped and counted. Throws Error "file: ..." for a missing column.
struct MapperSamples {
  std::vector<std::string> cameras;
  std::vector<double> times_s;
  std::vector<Eigen::VectorXd> pixels;
  std::vector<Eigen::Vector3d> positions;
  int skipped_pixels = 0, skipped_mocap = 0;
};
MapperSamples read_mapper_samples(const std::filesystem::path& pixels_csv, const std::filesystem::path& mocap_csv,
                                  double max_gap_s = 0.05);

}  // namespace skyfix
