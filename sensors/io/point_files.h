// Named 3D points from CSV or GeoJSON files: camera centres, check points, control points.
//
//   PointSet a = read_point_set("shots.geojson");          // lat/lon -> UTM (zone of the first point)
//   PointSet b = read_point_set("exif.csv", a.utm_zone);   // forced into the same zone
//   auto pairs = pair_points(a, b);                         // by name, else by order
//
// CSV: a header row; the name column is the first of name, filename, file, sourcefile, image,
// label, id (optional); coordinates either x, y, z (or e, n, u / easting, northing, up:
// metres in any Cartesian frame) or lat, lon, alt (latitude/longitude in degrees, also
// gpslatitude, gpslongitude, gpsaltitude, altitude; alt in metres), converted to UTM.
// GeoJSON: Point features [lon, lat, alt] (WGS84, RFC 7946), converted to UTM; the name is
// the first of the properties filename, name, id. Names are compared by their file name
// part ("images/DJI_0018.JPG" pairs with "DJI_0018.JPG").
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <vector>

namespace skyfix {

struct PointSet {
  std::string source;
  std::vector<std::string> names;  // empty strings when the file has none
  std::vector<Eigen::Vector3d> points;
  int utm_zone = 0;  // 0: Cartesian coordinates as given
  bool has_names() const;
};

// Throws Error "file:line: ..." on an unreadable file or a row without coordinates.
PointSet read_point_set(const std::filesystem::path& file, int force_zone = -1);

struct PointPairs {
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> from, to;
  std::vector<std::string> unmatched;  // names in only one of the sets
};
// By name when both sets have names, else by order (then the sizes must agree). Throws Error
// when one set is in UTM and the other Cartesian, or in different zones.
PointPairs pair_points(const PointSet& from, const PointSet& to);

}  // namespace skyfix
