#include "skyfix/apps/cli_georef.h"

#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>

#include "skyfix/apps/cli.h"
#include "skyfix/apps/progress.h"
#include "skyfix/core/base/diagnostics.h"
#include "skyfix/estimators/georef/georef_job.h"
#include "skyfix/estimators/georef/helmert.h"
#include "skyfix/sensors/io/point_files.h"

namespace skyfix::cli {
namespace {

void print_diagnostics(const Diagnostics& d) {
  if (!d.items().empty()) std::cerr << d.str();
}

struct GeorefArgs {
  std::string config;
  std::vector<std::string> sets;
  bool quiet = false;
};

int run_georef_command(const GeorefArgs& a) {
  Diagnostics d;
  const GeorefOptions o = load_georef(a.config, a.sets, d);
  print_diagnostics(d);
  if (d.has_errors()) return kInvalid;
  try {
    std::map<std::string, std::unique_ptr<Progress>> bars;
    const GeorefSummary s = run_georef(o, [&](int done, int total, const std::string& stage) {
      auto& bar = bars[stage];
      if (!bar) bar = std::make_unique<Progress>("georef: " + stage, a.quiet);
      (*bar)(done, total);
    });
    if (!a.quiet)
      std::cout << s.table() << "wrote " << s.folder.string() << "/ (geo.txt, cameras.csv, footprints.geojson"
                << (o.output.geotag ? ", images/" : "") << (o.output.ortho ? ", ortho/" : "") << ", summary.json)\n";
    return s.kept > 0 ? kOk : kRunFailed;
  } catch (const std::exception& e) {
    std::cerr << "skyfix georef: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

struct HelmertArgs {
  std::string from, to, json, loss = "none";
  double sigma = 0, robust_scale = 2.0, outlier_sigma = 3.0;
  bool quiet = false;
};

int run_helmert_command(const HelmertArgs& a) {
  try {
    const PointSet from = read_point_set(a.from);
    const PointSet to = read_point_set(a.to, from.utm_zone > 0 ? from.utm_zone : -1);
    const PointPairs p = pair_points(from, to);
    if (!p.unmatched.empty())
      std::cerr << "skyfix helmert: " << p.unmatched.size()
                << " points without a partner (left out): " << p.unmatched.front()
                << (p.unmatched.size() > 1 ? ", ..." : "") << "\n";
    HelmertOptions ho;
    ho.loss = a.loss;
    ho.prior_sigma_m = a.sigma;
    ho.robust_scale = a.robust_scale;
    ho.outlier_sigma = a.outlier_sigma;
    const HelmertResult h = fit_helmert(p.from, p.to, ho);
    if (!a.quiet) {
      std::cout << "from " << a.from << " to " << a.to;
      if (from.utm_zone) std::cout << " (UTM zone " << from.utm_zone << ")";
      std::cout << "\n" << helmert_report(h, p.names);
    }
    if (!a.json.empty()) {
      std::ofstream out(a.json);
      if (!out) throw Error("cannot write '" + a.json + "'");
      out << helmert_json(h, p.names);
    }
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "skyfix helmert: error: " << e.what() << "\n";
    return kRunFailed;
  }
}

}  // namespace

std::function<int()> add_georef_commands(CLI::App& app) {
  auto g = std::make_shared<GeorefArgs>();
  auto* georef = app.add_subcommand(
      "georef",
      "direct georeferencing: photos on a GNSS track, selected, as geo.txt, geotags, footprints, orthophotos");
  georef->add_option("config", g->config, "georef TOML file (see `skyfix describe georef`, configs/georef.toml)")
      ->required();
  georef->add_option("--set", g->sets, "override a setting: section.key=value (repeatable)");
  georef->add_flag("-q,--quiet", g->quiet, "no progress or table");
  georef->fallthrough();

  auto h = std::make_shared<HelmertArgs>();
  auto* helmert = app.add_subcommand(
      "helmert", "7-parameter Helmert transform between two point sets, by least squares, with formal 1-sigma errors");
  helmert->add_option("--from", h->from, "points to transform: CSV (name, x, y, z or lat, lon, alt) or GeoJSON Points")
      ->required();
  helmert->add_option("--to", h->to, "target points, same forms; paired by name (else by order)")->required();
  helmert->add_option("--loss", h->loss, "none, huber or cauchy (robust to outliers)")
      ->check(CLI::IsMember({"none", "huber", "cauchy"}))
      ->capture_default_str();
  helmert->add_option("--robust-scale", h->robust_scale, "loss scale, x the residuals' robust sigma")
      ->capture_default_str();
  helmert->add_option("--outlier-sigma", h->outlier_sigma, "flag points with a residual above this many sigma0")
      ->capture_default_str();
  helmert->add_option("--sigma", h->sigma,
                      "known 1-sigma of the points per coordinate, m (default: a posteriori sigma0)");
  helmert->add_option("--json", h->json, "also write the result as JSON");
  helmert->add_flag("-q,--quiet", h->quiet, "print nothing");
  helmert->fallthrough();
  return [georef, helmert, g, h]() {
    if (*georef) return run_georef_command(*g);
    if (*helmert) return run_helmert_command(*h);
    return -1;
  };
}

}  // namespace skyfix::cli
