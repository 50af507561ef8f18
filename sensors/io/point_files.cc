#include "skyfix/sensors/io/point_files.h"

#include <ogrsf_frmts.h>

#include <map>
#include <memory>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix {
namespace fs = std::filesystem;
namespace {

Eigen::Vector3d to_utm3(double lat, double lon, double alt, int& zone) {
  const geo::UtmCoord u = geo::to_utm({lat, lon}, zone > 0 ? zone : -1);
  if (zone <= 0) zone = u.zone;
  return {u.easting_m, u.northing_m, alt};
}

PointSet read_geojson(const fs::path& file, int zone) {
  ensure_gdal_registered();
  const char* drivers[] = {"GeoJSON", nullptr};
  std::unique_ptr<GDALDataset> ds(
      GDALDataset::Open(file.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, drivers, nullptr, nullptr));
  if (!ds || ds->GetLayerCount() < 1)
    throw Error("cannot read GeoJSON '" + file.string() + "': " + CPLGetLastErrorMsg());
  PointSet s;
  s.source = file.string();
  OGRLayer* layer = ds->GetLayer(0);
  int n = 0;
  for (auto& f : *layer) {
    ++n;
    const OGRGeometry* g = f->GetGeometryRef();
    if (!g || wkbFlatten(g->getGeometryType()) != wkbPoint)
      throw Error(file.string() + ": feature " + std::to_string(n) + " is not a Point");
    const auto* p = g->toPoint();
    s.points.push_back(to_utm3(p->getY(), p->getX(), p->Is3D() ? p->getZ() : 0, zone));
    std::string name;
    for (const char* key : {"filename", "name", "id"})
      if (f->GetFieldIndex(key) >= 0 && f->IsFieldSetAndNotNull(f->GetFieldIndex(key))) {
        name = f->GetFieldAsString(key);
        break;
      }
    s.names.push_back(name);
  }
  s.utm_zone = zone;
  return s;
}

}  // namespace

bool PointSet::has_names() const {
  if (names.empty()) return false;
  for (const auto& n : names)
    if (n.empty()) return false;
  return true;
}

PointSet read_point_set(const fs::path& file, int zone) {
  if (!fs::exists(file)) throw Error("point file '" + file.string() + "' does not exist");
  const std::string ext = to_lower(file.extension().string());
  if (ext == ".geojson" || ext == ".json") return read_geojson(file, zone);
  const CsvTable t = CsvTable::read(file);
  PointSet s;
  s.source = file.string();
  const int cn = t.column_of_any({"name", "filename", "file", "sourcefile", "image", "label", "id"});
  int cx = t.column_of_any({"x", "e", "easting", "east", "easting_m"}),
      cy = t.column_of_any({"y", "n", "northing", "north", "northing_m"}),
      cz = t.column_of_any({"z", "u", "up", "alt_m", "alt", "altitude", "h"});
  const int clat = t.column_of_any({"lat", "latitude", "gpslatitude", "lat_deg"}),
            clon = t.column_of_any({"lon", "lng", "longitude", "gpslongitude", "lon_deg"}),
            calt = t.column_of_any({"alt_m", "alt", "altitude", "gpsaltitude", "altitudewgs84", "z", "h"});
  const bool geographic = (cx < 0 || cy < 0) && clat >= 0 && clon >= 0;
  if (!geographic && (cx < 0 || cy < 0))
    throw Error(t.name() + ": no coordinates: the header needs x, y[, z] (or e, n, u) or lat, lon[, alt]; it has " +
                join(t.header(), ", "));
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const std::string where = t.name() + ":" + std::to_string(t.line(r));
    if (geographic) {
      const auto lat = t.number(r, clat), lon = t.number(r, clon);
      if (!lat || !lon) throw Error(where + ": no latitude or longitude");
      s.points.push_back(to_utm3(*lat, *lon, calt >= 0 ? t.number(r, calt).value_or(0) : 0, zone));
    } else {
      const auto x = t.number(r, cx), y = t.number(r, cy);
      if (!x || !y) throw Error(where + ": no x or y");
      s.points.emplace_back(*x, *y, cz >= 0 ? t.number(r, cz).value_or(0) : 0);
    }
    s.names.push_back(cn >= 0 ? t.cell(r, cn) : "");
  }
  s.utm_zone = geographic ? zone : 0;
  return s;
}

PointPairs pair_points(const PointSet& a, const PointSet& b) {
  if ((a.utm_zone == 0) != (b.utm_zone == 0) || a.utm_zone != b.utm_zone)
    throw Error("'" + a.source + "' and '" + b.source + "' are in different frames (" +
                (a.utm_zone ? "UTM zone " + std::to_string(a.utm_zone) : std::string("Cartesian")) + " and " +
                (b.utm_zone ? "UTM zone " + std::to_string(b.utm_zone) : std::string("Cartesian")) +
                "); give both as lat/lon or both in one frame");
  PointPairs p;
  if (a.has_names() && b.has_names()) {
    auto base = [](const std::string& n) { return fs::path(n).filename().string(); };
    std::map<std::string, std::size_t> in_b;
    for (std::size_t j = 0; j < b.names.size(); ++j) in_b[base(b.names[j])] = j;
    std::map<std::string, bool> used;
    for (std::size_t i = 0; i < a.names.size(); ++i) {
      const std::string n = base(a.names[i]);
      auto it = in_b.find(n);
      if (it == in_b.end()) {
        p.unmatched.push_back(n);
        continue;
      }
      used[n] = true;
      p.names.push_back(n);
      p.from.push_back(a.points[i]);
      p.to.push_back(b.points[it->second]);
    }
    for (const auto& [n, _] : in_b)
      if (!used.count(n)) p.unmatched.push_back(n);
    return p;
  }
  if (a.points.size() != b.points.size())
    throw Error("'" + a.source + "' has " + std::to_string(a.points.size()) + " points and '" + b.source + "' " +
                std::to_string(b.points.size()) +
                "; without names in both, points pair by order and the counts must agree");
  p.from = a.points;
  p.to = b.points;
  for (std::size_t i = 0; i < a.points.size(); ++i)
    p.names.push_back(a.names[i].empty() ? std::to_string(i + 1) : a.names[i]);
  return p;
}

}  // namespace skyfix
