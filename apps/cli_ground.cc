#include "skyfix/apps/cli_ground.h"

#include <fstream>
#include <iostream>
#include <random>

#include "skyfix/apps/cli.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/estimators/ground/cage_dataset.h"
#include "skyfix/estimators/ground/svr_mapper.h"
#include "skyfix/sensors/camera/camera_model.h"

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

struct CageDatasetArgs {
  std::string rig, out;
  double duration_s = 60, noise_px = 1.0, drone_radius_m = 0.5, max_start_s = 5;
  std::vector<double> size_m = {50, 50, 30};
  double margin_m = 4;
  bool geometric = false, survey = false;
  unsigned seed = 1;
};

int run_cage_dataset(const CageDatasetArgs& a) {
  try {
    const auto posed = load_posed_cameras(a.rig);
    if (a.size_m.size() != 3) throw Error("--size-m takes three numbers: x,y,z in metres");
    sim::CageOptions c;
    c.size_m = {a.size_m[0], a.size_m[1], a.size_m[2]};
    c.margin_m = a.margin_m;
    c.duration_s = a.duration_s;
    c.noise_px = a.noise_px;
    c.seed = a.seed;
    // Each camera started by hand: its clock runs up to max_start_s ahead of the truth's.
    std::mt19937 rng(a.seed * 31u + 7u);
    std::uniform_real_distribution<double> start(0, a.max_start_s);
    std::vector<sim::CageCamera> cams;
    std::vector<std::string> names;
    for (const auto& p : posed) {
      cams.push_back({p.model, p.pose.centre, p.pose.q_world_camera});
      names.push_back(p.name);
      c.rates_hz.push_back(p.fps);
      c.clock_offset_s.push_back(start(rng));
    }
    std::cout << "simulating   " << cams.size() << " cameras from " << a.rig << ", " << a.duration_s << " s, "
              << (a.geometric ? "geometric labels (" + format_fixed(a.noise_px, 1) + " px)"
                              : std::string("rendered frames through the blob detector"))
              << std::endl;
    const sim::CageSim s = sim::simulate_cage(c, cams);
    CageDatasetOptions o;
    o.render = !a.geometric;
    o.survey = a.survey;
    o.scene.structure_half_m = 0;  // outdoors: no cage overhead
    o.scene.drone_radius_m = a.drone_radius_m;
    o.progress = [](const std::string& m) { std::cout << "camera       " << m << std::endl; };
    write_cage_dataset(s, names, a.out, o);
    std::cout << "wrote        " << a.out << " (cameras.txt, calibration/, detections/, trajectory/rtk.txt with time "
              << "stamps, sync_alpha/beta.csv" << (a.survey ? ", camera-locations/campos.txt" : "")
              << ", truth/cameras.csv)\n"
              << "next         skyfix run configs/ground/multiview.toml --set labels.path=" << a.out
              << " --set trajectory.path=OUT.csv\n";
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "skyfix cage-dataset: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

}  // namespace

std::function<int()> add_ground_commands(CLI::App& app) {
  auto d = std::make_shared<CageDatasetArgs>();
  auto* cage = app.add_subcommand(
      "cage-dataset",
      "simulate a flight over posed ground cameras (a rig file) and write it as a multi-camera data set with the truth");
  cage->add_option("--rig", d->rig, "rig file: cameras with centre_m, q_world_camera and fps (configs/rigs/field7.toml)")
      ->required();
  cage->add_option("--out", d->out, "data set folder to write (the upstream layout)")->required();
  cage->add_option("--duration-s", d->duration_s, "length of the flight, s")->capture_default_str();
  cage->add_option("--size-m", d->size_m, "flight volume x,y,z in metres, centred on the origin, from the ground")
      ->delimiter(',')
      ->capture_default_str();
  cage->add_option("--margin-m", d->margin_m, "the path keeps this far inside the volume, m")->capture_default_str();
  cage->add_option("--drone-radius-m", d->drone_radius_m, "radius of the drone as rendered, m")->capture_default_str();
  cage->add_option("--max-start-s", d->max_start_s, "each camera starts recording up to this late, s (random)")
      ->capture_default_str();
  cage->add_flag("--geometric", d->geometric,
                 "labels are the true projection with --noise-px of noise (no images rendered; much faster)");
  cage->add_option("--noise-px", d->noise_px, "label noise of --geometric, px (1-sigma per axis)")->capture_default_str();
  cage->add_flag("--survey", d->survey, "write camera-locations/campos.txt (the true camera centres)");
  cage->add_option("--seed", d->seed, "the path, the noise and the start offsets")->capture_default_str();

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
  return [train, a, cage, d]() { return *train ? run_train(*a) : *cage ? run_cage_dataset(*d) : -1; };
}

}  // namespace skyfix::cli
