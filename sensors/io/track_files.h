// Position tracks as files that GIS and evaluation tools read.
//
//   TrackFileWriter w("fixes.geojson", TrackFormat::kGeoJson, "skyfix");
//   w.add(t_ns, pose);   // ok estimates only; others are counted in skipped()
//   w.close();           // writes the closing part (also done by the destructor)
//
// Formats:
//   GeoJSON  a FeatureCollection, one Point [lon, lat, alt] per estimate, with time (ISO 8601
//            UTC), unix_ns, source, heading_deg, std_east_m, std_north_m, inliers
//   KML      a Folder "fixes" with one Point Placemark per estimate (TimeStamp), and a
//            LineString Placemark "track" through them, for Google Earth
//   GPX 1.1  one track (trk/trkseg), a trkpt per estimate with ele and time
//   TUM      "timestamp tx ty tz qx qy qz qw" per line (seconds; metres east/north/up from the
//            first estimate's UTM position; the rotation is the heading about up only, as a
//            position estimate carries no roll or pitch), for evo and the TUM RGB-D tools
// Rows are flushed every `flush_every` estimates; the XML/JSON closing part is written at
// close, so a killed run leaves GeoJSON/KML/GPX unterminated (TUM stays valid line by line).
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "skyfix/core/base/time.h"
#include "skyfix/core/msg/estimates.h"

namespace skyfix {

enum class TrackFormat { kGeoJson, kKml, kGpx, kTum };

class TrackFileWriter {
 public:
  TrackFileWriter(const std::filesystem::path& file, TrackFormat format, std::string name, int flush_every = 100);
  ~TrackFileWriter();
  TrackFileWriter(const TrackFileWriter&) = delete;
  TrackFileWriter& operator=(const TrackFileWriter&) = delete;

  void add(Timestamp t_ns, const msg::PoseEstimate& pose);
  void close();
  int written() const { return written_; }
  int skipped() const { return skipped_; }

 private:
  std::filesystem::path file_;
  TrackFormat format_;
  std::string name_;
  int flush_every_;
  std::ofstream out_;
  bool closed_ = false;
  int written_ = 0, skipped_ = 0;
  std::vector<std::string> kml_line_;  // lon,lat,alt of each point, for the track
  bool have_origin_ = false;
  double origin_e_ = 0, origin_n_ = 0, origin_u_ = 0;
  int origin_zone_ = 0;
};

// "2026-12-14T03:16:23.250Z"
std::string iso8601_utc(Timestamp t_ns);

}  // namespace skyfix
