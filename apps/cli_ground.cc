#include "skyfix/apps/cli_ground.h"

#include <fstream>
#include <iostream>

#include "skyfix/apps/cli.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/estimators/ground/svr_mapper.h"

namespace skyfix::cli {
namespace {

struct TrainArgs {
  std::string pixels, mocap, out;
  double C = 1000, gamma = 1, epsilon = 0.005, max_gap_s = 0.05;
  bool grid = false;
  unsigned seed = 1;
};

int run_train(const TrainArgs& a) {
  try {
    const MapperSamples s = read_mapper_samples(a.pixels, a.mocap, a.max_gap_s);
    std::cout << "samples      " << s.pixels.size() << " (" << join(s.cameras, ", ") << ")";
    if (s.skipped_pixels || s.skipped_mocap)
      std::cout << "; skipped " << s.skipped_pixels << " rows without every pixel, " << s.skipped_mocap
                << " outside the motion capture";
    std::cout << std::endl;
    if (s.pixels.size() < 10) throw Error("fewer than 10 samples: nothing to train on");
    SvrMapperOptions o;
    o.C = a.C, o.gamma = a.gamma, o.epsilon = a.epsilon, o.grid_search = a.grid;
    if (a.grid) std::cout << "grid search  C x gamma, 5-fold cross-validation on the training split ...\n";
    SvrMapper model;
    const MapperEvaluation e = evaluate_80_20(s.pixels, s.positions, o, a.seed, &model, [](const std::string& m) {
      std::cout << "             " << m << " ..." << std::endl;  // flushed: training takes minutes
    });
    std::cout << "split        " << e.train << " train, " << e.test << " test (80/20, seed " << a.seed << ")\n"
              << "model        epsilon-SVR per axis, RBF, C " << e.chosen.C << ", gamma " << e.chosen.gamma
              << ", epsilon " << e.chosen.epsilon << "\n"
              << "test RMSE    " << format_fixed(1e3 * e.rmse_m, 1) << " mm 3D (x "
              << format_fixed(1e3 * e.rmse_axis_m.x(), 1) << ", y " << format_fixed(1e3 * e.rmse_axis_m.y(), 1)
              << ", z " << format_fixed(1e3 * e.rmse_axis_m.z(), 1) << " mm)\n";
    std::filesystem::path out = a.out;
    if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
    model.save(out);
    std::filesystem::path json = out;
    json.replace_extension(".json");
    std::ofstream(json) << "{\"samples\": " << s.pixels.size() << ", \"train\": " << e.train << ", \"test\": " << e.test
                        << ", \"C\": " << e.chosen.C << ", \"gamma\": " << e.chosen.gamma
                        << ", \"epsilon\": " << e.chosen.epsilon << ", \"test_rmse_m\": " << format_fixed(e.rmse_m, 5)
                        << ", \"test_rmse_axis_m\": [" << format_fixed(e.rmse_axis_m.x(), 5) << ", "
                        << format_fixed(e.rmse_axis_m.y(), 5) << ", " << format_fixed(e.rmse_axis_m.z(), 5) << "]}\n";
    std::cout << "wrote        " << out.string() << " (trained on the 80 %) and " << json.string() << "\n";
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "skyfix train-mapper: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

}  // namespace

std::function<int()> add_ground_commands(CLI::App& app) {
  auto a = std::make_shared<TrainArgs>();
  auto* train = app.add_subcommand(
      "train-mapper", "train the ground tracker's SVR mapper on synchronized pixels and motion capture (80/20 split)");
  train->add_option("--pixels", a->pixels, "CSV: time_s and a NAME_x, NAME_y pair per camera, one row per synced set")
      ->required();
  train->add_option("--mocap", a->mocap, "CSV: time_s, x, y, z (m) of the motion capture")->required();
  train->add_option("--out", a->out, "model file (YAML); a JSON summary beside it")->required();
  train->add_option("--C", a->C, "SVR regularization (the seed: 1000)")->capture_default_str();
  train->add_option("--gamma", a->gamma, "RBF gamma on standardized inputs (the seed: 1)")->capture_default_str();
  train->add_option("--epsilon", a->epsilon, "epsilon tube, standardized output units")->capture_default_str();
  train->add_flag("--grid-search", a->grid, "choose C and gamma by 5-fold cross-validation on the training split");
  train->add_option("--seed", a->seed, "shuffle of the 80/20 split")->capture_default_str();
  train->add_option("--max-gap-s", a->max_gap_s, "largest motion-capture gap to interpolate across, s")
      ->capture_default_str();
  return [train, a]() { return *train ? run_train(*a) : -1; };
}

}  // namespace skyfix::cli
