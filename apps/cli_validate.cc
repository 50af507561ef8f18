#include "skyfix/apps/cli_validate.h"

#include <iostream>

#include "skyfix/apps/cli.h"
#include "skyfix/apps/cli_bench.h"
#include "skyfix/apps/cli_swarm.h"
#include "skyfix/estimators/georef/georef_job.h"
#include "skyfix/estimators/localization/reference_views.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/sim/simulator.h"

namespace skyfix::cli {
namespace {

int report(const std::string& config, const Diagnostics& d, const std::string& ok_what) {
  if (!print_diagnostics(config, d)) return kInvalid;
  std::cout << config << ": ok (" << ok_what << ")\n";
  return kOk;
}

int validate_rig(const std::string& config) {
  try {
    const auto cameras = load_rig_cameras(config);
    load_rig_mounts(config);
    load_rig_poses(config);
    std::cout << config << ": ok (rig, " << cameras.size() << " camera" << (cameras.size() == 1 ? "" : "s") << ")\n";
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return kInvalid;
  }
}

}  // namespace

int validate_job_config(const std::string& kind, const std::string& config, const std::vector<std::string>& sets,
                        const std::function<void(const std::vector<std::filesystem::path>&)>& load_plugins) {
  Diagnostics d;
  if (kind == "simulate") {
    sim::load_simulation(config, sets, d);
    return report(config, d, "simulate config");
  }
  if (kind == "georef") {
    load_georef(config, sets, d);
    return report(config, d, "georef job");
  }
  if (kind == "db-prepare") {
    load_db_prepare(config, sets, d);
    return report(config, d, "db prepare job");
  }
  if (kind == "bench") return validate_bench(config, sets, load_plugins);
  if (kind == "swarm") return validate_swarm(config, sets, [&] { load_plugins({}); });
  if (kind == "rig") return validate_rig(config);
  std::cerr << config << ": error: no validator for kind \"" << kind << "\"\n";
  return kInvalid;
}

}  // namespace skyfix::cli
