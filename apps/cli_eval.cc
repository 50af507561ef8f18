#include "skyfix/apps/cli_eval.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <memory>

#include "skyfix/apps/cli.h"
#include "skyfix/estimators/evaluation/flight_report.h"
#include "skyfix/estimators/evaluation/trajectory.h"
#include "skyfix/sensors/io/mcap_reader.h"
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
  std::string mcap, fused_topic = "/fusion/pose", gnss_topic = "/data/gnss", vgps_topic = "/map/fix";
  int size = 1400;
};

// --mcap: the recording's topics back as the csv_sink files they stand for, beside the
// report's outputs ("<stem>.fusion_pose.csv", ...). A topic missing from the recording is an error
// for the fused poses, and leaves GNSS or visual GPS out of the report.
void csvs_from_recording(ReportArgs& a) {
  const auto msgs = read_mcap_messages(a.mcap, {a.fused_topic, a.gnss_topic, a.vgps_topic});
  const std::string stem = std::filesystem::path(a.mcap).replace_extension().string();
  auto take = [&](const std::string& topic, std::string& csv, bool required) {
    auto it = msgs.find(topic);
    if (it == msgs.end()) {
      if (required)
        throw Error(a.mcap + " has no topic " + topic + "; name the fused poses' topic with --fused-topic (" +
                    "`skyfix run --record` writes /NODE/PORT)");
      std::cerr << "skyfix report: " << a.mcap << " has no topic " << topic << "; left out\n";
      return;
    }
    csv = stem + "." + std::filesystem::path(topic).relative_path().string();
    std::replace(csv.begin() + static_cast<std::ptrdiff_t>(stem.size()), csv.end(), '/', '_');
    csv += ".csv";
    mcap_topic_to_csv(it->second, csv);
  };
  take(a.fused_topic, a.fused, true);
  take(a.gnss_topic, a.gnss, false);
  take(a.vgps_topic, a.vgps, false);
}

int run_report(ReportArgs a) {
  try {
    if (!a.mcap.empty() && !a.fused.empty()) throw Error("give --fused (CSV files) or --mcap (a recording), not both");
    if (a.mcap.empty() && a.fused.empty()) throw Error("give --fused FUSED.csv, or --mcap RUN.mcap (skyfix run --record)");
    if (!a.mcap.empty()) csvs_from_recording(a);
    const FlightReport r = make_flight_report({a.dataset, a.fused, a.gnss, a.vgps});
    const std::filesystem::path stem =
        std::filesystem::path(a.mcap.empty() ? a.fused : a.mcap).replace_extension();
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
  c->add_option("--fused", a->fused, "csv_sink of the fused PoseEstimate (or --mcap)");
  c->add_option("--mcap", a->mcap, "a recording (skyfix run --record) instead of the CSV files: its topics below");
  c->add_option("--fused-topic", a->fused_topic, "--mcap: the fused poses' topic")->capture_default_str();
  c->add_option("--gnss-topic", a->gnss_topic, "--mcap: the GnssFix topic (left out when absent)")->capture_default_str();
  c->add_option("--vgps-topic", a->vgps_topic, "--mcap: the visual GPS fixes' topic (left out when absent)")->capture_default_str();
  c->add_option("--gnss", a->gnss, "csv_sink of the GnssFix stream (GNSS alone, for comparison)");
  c->add_option("--vgps", a->vgps, "csv_sink of the visual GPS fixes (frames localized)");
  c->add_option("--png", a->png, "picture of truth, GNSS and fused over the map (default: FUSED or MCAP + .report.png)");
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
