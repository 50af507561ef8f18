#include "skyfix/apps/cli_eval.h"

#include <opencv2/imgcodecs.hpp>

#include <fstream>
#include <iostream>
#include <memory>

#include "skyfix/apps/cli.h"
#include "skyfix/estimators/evaluation/flight_report.h"
#include "skyfix/estimators/evaluation/trajectory.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix::cli {
namespace {

struct EvalArgs {
  std::string truth, est, json, png, map, errors;
  double segment = 100, min_drift_distance = 200;
  int size = 1200;
  bool quiet = false, print_json = false;
};

int run_eval(const EvalArgs& a) {
  try {
    int zone = 0;
    const auto truth = read_trajectory_csv(a.truth, zone);
    const auto est = read_trajectory_csv(a.est, zone);
    const TrajectoryMetrics m = evaluate_trajectory(truth, est, a.segment, a.min_drift_distance);
    const std::filesystem::path stem = std::filesystem::path(a.est).replace_extension();
    const std::string json = a.json.empty() ? stem.string() + ".eval.json" : a.json;
    const std::string png = a.png.empty() ? stem.string() + ".eval.png" : a.png;
    std::ofstream(json) << to_json(m);
    std::unique_ptr<GeoRaster> map;
    if (!a.map.empty()) {
      map = std::make_unique<GeoRaster>(GeoRaster::load(a.map));
      if (zone == kLocalFrame)
        throw Error("--map " + a.map + ": the trajectories are in a local x_m, y_m frame; a map needs lat, lon");
      if (map->utm_zone() != zone)
        throw Error(a.map + " is in UTM zone " + std::to_string(map->utm_zone()) + ", the trajectories in zone " +
                    std::to_string(zone) + "; the plot needs one frame");
    }
    if (!cv::imwrite(png, plot_trajectory(m, map.get(), a.size), {cv::IMWRITE_PNG_COMPRESSION, 9}))
      throw Error("cannot write " + png);
    if (!a.errors.empty()) write_errors_csv(m, a.errors);
    if (a.print_json)
      std::cout << to_json(m);
    else if (!a.quiet)
      std::cout << to_text(m) << "wrote " << json << " and " << png << "\n";
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "skyfix eval: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

struct ReportArgs {
  std::string dataset, fused, gnss, vgps, png, json;
  int size = 1400;
};

int run_report(const ReportArgs& a) {
  try {
    const FlightReport r = make_flight_report({a.dataset, a.fused, a.gnss, a.vgps});
    const std::filesystem::path stem = std::filesystem::path(a.fused).replace_extension();
    const std::string png = a.png.empty() ? stem.string() + ".report.png" : a.png;
    const std::string json = a.json.empty() ? stem.string() + ".report.json" : a.json;
    std::ofstream(json) << to_json(r);
    const auto manifest_map = std::filesystem::path(a.dataset) / "world.tif";
    std::unique_ptr<GeoRaster> map;
    if (std::filesystem::exists(manifest_map)) map = std::make_unique<GeoRaster>(GeoRaster::load(manifest_map));
    if (map && map->utm_zone() != r.utm_zone) map.reset();
    if (!cv::imwrite(png, plot_flight(r, map.get(), a.size), {cv::IMWRITE_PNG_COMPRESSION, 9}))
      throw Error("cannot write " + png);
    std::cout << to_text(r) << "picture: " << png << "\nmetrics: " << json << "\n";
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "skyfix report: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

}  // namespace

std::function<int()> add_report_command(CLI::App& app) {
  auto a = std::make_shared<ReportArgs>();
  auto* c = app.add_subcommand("report", "a GNSS-denied flight in ten seconds: fused and GNSS errors, spoof flags, a picture");
  c->add_option("--dataset", a->dataset, "the simulated dataset folder (truth.csv, manifest.toml, world.tif)")->required();
  c->add_option("--fused", a->fused, "csv_sink of the fused PoseEstimate")->required();
  c->add_option("--gnss", a->gnss, "csv_sink of the GnssFix stream (GNSS alone, for comparison)");
  c->add_option("--vgps", a->vgps, "csv_sink of the visual GPS fixes (frames localized)");
  c->add_option("--png", a->png, "picture of truth, GNSS and fused over the map (default: FUSED + .report.png)");
  c->add_option("--json", a->json, "metrics (default: FUSED + .report.json)");
  c->add_option("--size", a->size, "long side of the picture, px")->check(CLI::Range(64, 20000))->capture_default_str();
  c->fallthrough();
  return [c, a]() { return *c ? run_report(*a) : -1; };
}

std::function<int()> add_eval_command(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  auto* eval = app.add_subcommand("eval", "score a trajectory against ground truth: ATE, RPE, drift %, percentiles");
  eval->add_option("--truth", a->truth, "truth CSV: timestamp_ns, lat, lon[, alt_m] (a dataset's truth.csv), or timestamp_ns, x_m, y_m[, z_m] in a local "
                   "frame (cage_sim's truth)")
      ->required();
  eval->add_option("--est", a->est, "estimate CSV: csv_sink of a PoseEstimate (rows not ok are skipped), or of a Track3D in the truth's "
                   "local frame (rows neither ok nor measured are skipped)")->required();
  eval->add_option("--json", a->json, "metrics file (default: EST without extension + .eval.json)");
  eval->add_option("--png", a->png, "plot of estimate against truth (default: EST + .eval.png)");
  eval->add_option("--errors", a->errors, "also write the error of every sample (timestamp_ns, distance_m, error_east_m, ...)");
  eval->add_option("--map", a->map, "draw over this georeferenced raster (e.g. the dataset's world.tif)");
  eval->add_option("--size", a->size, "long side of the plot, px")->check(CLI::Range(64, 20000))->capture_default_str();
  eval->add_option("--segment", a->segment, "RPE path segment, m")->capture_default_str();
  eval->add_option("--min-drift-distance", a->min_drift_distance, "max drift % counts from this distance, m")
      ->capture_default_str();
  eval->add_flag("-q,--quiet", a->quiet, "print nothing (files are still written)");
  eval->add_flag("--json-stdout", a->print_json, "print the JSON metrics instead of the table");
  eval->fallthrough();
  return [eval, a]() { return *eval ? run_eval(*a) : -1; };
}

}  // namespace skyfix::cli
