// Dataset folders written by `skyfix simulate` (see sensors/sim/simulator.h for the layout):
// the manifest, and the files it names, resolved against the folder.
#pragma once

#include <filesystem>
#include <string>

namespace skyfix {

struct DatasetManifest {
  std::filesystem::path dir;
  std::filesystem::path world, rig, frames, sensors, truth;  // absolute
  std::string camera = "down", vehicle, generator;
  double origin_lat = 0, origin_lon = 0, ground_alt_m = 0;
  int utm_zone = 0;
  int frames_count = 0;
};

// Throws Error "dir/manifest.toml:line:col: ..." when the manifest is missing or malformed.
DatasetManifest read_dataset_manifest(const std::filesystem::path& dir);

}  // namespace skyfix
