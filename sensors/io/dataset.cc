#include "skyfix/sensors/io/dataset.h"

#include <toml++/toml.h>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

DatasetManifest read_dataset_manifest(const std::filesystem::path& dir) {
  const auto file = dir / "manifest.toml";
  if (!std::filesystem::exists(file))
    throw Error("'" + dir.string() + "' is not a skyfix dataset (no manifest.toml); make one with `skyfix simulate`");
  toml::table t;
  try {
    t = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw Error(file.string() + ":" + std::to_string(e.source().begin.line) + ":" +
                std::to_string(e.source().begin.column) + ": " + std::string(e.description()));
  }
  DatasetManifest m;
  m.dir = dir;
  auto path = [&](const char* key) {
    auto v = t["dataset"][key].value<std::string>();
    if (!v) throw Error(file.string() + ": [dataset] has no '" + key + "'");
    return (dir / *v).lexically_normal();
  };
  m.world = path("world");
  m.rig = path("rig");
  m.frames = path("frames");
  m.sensors = path("sensors");
  m.truth = path("truth");
  m.camera = t["dataset"]["camera"].value_or(std::string("down"));
  m.vehicle = t["dataset"]["vehicle"].value_or(std::string());
  m.generator = t["dataset"]["generator"].value_or(std::string());
  m.frames_count = static_cast<int>(t["dataset"]["frames_count"].value_or(std::int64_t{0}));
  m.origin_lat = t["dataset"]["origin"]["lat"].value_or(0.0);
  m.origin_lon = t["dataset"]["origin"]["lon"].value_or(0.0);
  m.utm_zone = static_cast<int>(t["dataset"]["origin"]["utm_zone"].value_or(std::int64_t{0}));
  m.ground_alt_m = t["dataset"]["origin"]["ground_alt_m"].value_or(0.0);
  auto numbers = [&](const char* key) {
    std::vector<double> v;
    if (auto* a = t["dataset"]["gnss"][key].as_array())
      for (const auto& e : *a)
        if (auto d = e.value<double>()) v.push_back(*d);
    return v;
  };
  m.gnss_outages_s = numbers("outages_s");
  m.gnss_spoofs = numbers("spoofs");
  if (auto s = t["dataset"]["start_utc"].value<std::string>())
    if (auto when = parse_iso8601_utc(*s)) m.start = *when;
  return m;
}

}  // namespace skyfix
