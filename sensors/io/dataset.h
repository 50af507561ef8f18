// Dataset folders written by `skyfix simulate` (see sensors/sim/simulator.h for the layout):
// the manifest, and the files it names, resolved against the folder.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "skyfix/core/base/time.h"

namespace skyfix {

struct DatasetManifest {
  std::filesystem::path dir;
  std::filesystem::path world, rig, frames, sensors, truth;  // absolute
  std::string camera = "down", vehicle, generator;
  double origin_lat = 0, origin_lon = 0, ground_alt_m = 0;
  int utm_zone = 0;
  int frames_count = 0;
  // What the simulator did to GNSS ([dataset.gnss]), seconds after start_utc: outage start, end
  // pairs; spoof start, end, east_m, north_m quadruples. Empty for other datasets.
  std::vector<double> gnss_outages_s, gnss_spoofs;
  Timestamp start = 0;  // start_utc (ns since the epoch); 0: not given
};

// Throws Error "dir/manifest.toml:line:col: ..." when the manifest is missing or malformed.
DatasetManifest read_dataset_manifest(const std::filesystem::path& dir);

}  // namespace skyfix
