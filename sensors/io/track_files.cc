#include "skyfix/sensors/io/track_files.h"

#include <fmt/format.h>

#include <cmath>
#include <ctime>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/core/geo/geodesy.h"

namespace skyfix {
namespace {

std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string num(double v, int digits = 3) { return std::isfinite(v) ? fmt::format("{:.{}f}", v, digits) : "null"; }

}  // namespace

std::string iso8601_utc(Timestamp t) {
  const std::time_t secs = static_cast<std::time_t>(t / 1000000000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  return fmt::format("{:04d}-{:02d}-{:02d}T{:02d}:{:02d}:{:02d}.{:03d}Z", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                     tm.tm_hour, tm.tm_min, tm.tm_sec, int((t % 1000000000) / 1000000));
}

TrackFileWriter::TrackFileWriter(const std::filesystem::path& file, TrackFormat format, std::string name,
                                 int flush_every)
    : file_(file), format_(format), name_(std::move(name)), flush_every_(flush_every) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  out_.open(file);
  if (!out_) throw Error("cannot write '" + file.string() + "' (check that its folder is writable)");
  switch (format_) {
    case TrackFormat::kGeoJson:
      out_ << "{\"type\": \"FeatureCollection\", \"name\": \"" << json_escape(name_) << "\", \"features\": [\n";
      break;
    case TrackFormat::kKml:
      out_ << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n"
           << "<name>" << xml_escape(name_) << "</name>\n<Folder><name>fixes</name>\n";
      break;
    case TrackFormat::kGpx:
      out_ << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<gpx version=\"1.1\" creator=\"skyfix\" "
           << "xmlns=\"http://www.topografix.com/GPX/1/1\">\n<trk><name>" << xml_escape(name_) << "</name><trkseg>\n";
      break;
    case TrackFormat::kTum: out_ << "# timestamp tx ty tz qx qy qz qw (s; m east/north/up from the first pose)\n"; break;
  }
}

TrackFileWriter::~TrackFileWriter() {
  try {
    close();
  } catch (...) {
  }
}

void TrackFileWriter::add(Timestamp t, const msg::PoseEstimate& p) {
  if (closed_) throw Error("track file '" + file_.string() + "' is closed");
  if (p.status != msg::FixStatus::kOk || !std::isfinite(p.lat_deg) || !std::isfinite(p.lon_deg)) {
    ++skipped_;
    return;
  }
  const double alt = std::isfinite(p.alt_m) ? p.alt_m : 0.0;
  const double se = std::sqrt(p.covariance_enu(0, 0)), sn = std::sqrt(p.covariance_enu(1, 1));
  switch (format_) {
    case TrackFormat::kGeoJson:
      out_ << (written_ ? ",\n" : "")
           << fmt::format("{{\"type\": \"Feature\", \"geometry\": {{\"type\": \"Point\", \"coordinates\": [{:.9f}, "
                          "{:.9f}, {:.3f}]}}, \"properties\": {{\"time\": \"{}\", \"unix_ns\": {}, \"source\": \"{}\", "
                          "\"heading_deg\": {}, \"std_east_m\": {}, \"std_north_m\": {}, \"std_up_m\": {}, "
                          "\"inliers\": {}}}}}",
                          p.lon_deg, p.lat_deg, alt, iso8601_utc(t), t, json_escape(p.source), num(p.heading_deg, 2),
                          num(se), num(sn), num(std::sqrt(p.covariance_enu(2, 2))), p.inliers);
      break;
    case TrackFormat::kKml: {
      const std::string c = fmt::format("{:.9f},{:.9f},{:.3f}", p.lon_deg, p.lat_deg, alt);
      kml_line_.push_back(c);
      out_ << "<Placemark><name>" << written_ << "</name><TimeStamp><when>" << iso8601_utc(t)
           << "</when></TimeStamp><Point><altitudeMode>absolute</altitudeMode><coordinates>" << c
           << "</coordinates></Point></Placemark>\n";
      break;
    }
    case TrackFormat::kGpx:
      out_ << fmt::format("<trkpt lat=\"{:.9f}\" lon=\"{:.9f}\"><ele>{:.3f}</ele><time>{}</time></trkpt>\n", p.lat_deg,
                          p.lon_deg, alt, iso8601_utc(t));
      break;
    case TrackFormat::kTum: {
      if (!have_origin_) {
        const geo::UtmCoord u = geo::to_utm({p.lat_deg, p.lon_deg});
        origin_zone_ = u.zone;
        origin_e_ = u.easting_m;
        origin_n_ = u.northing_m;
        origin_u_ = alt;
        have_origin_ = true;
      }
      const geo::UtmCoord u = geo::to_utm({p.lat_deg, p.lon_deg}, origin_zone_);
      // ENU yaw in (-pi, pi]: the quaternion's w is never negative (one form per rotation).
      const double yaw = std::isfinite(p.heading_deg) ? geo::heading_deg_to_enu_yaw_rad(p.heading_deg) : 0;
      out_ << fmt::format("{:.9f} {:.4f} {:.4f} {:.4f} 0 0 {:.9f} {:.9f}\n", t * 1e-9, u.easting_m - origin_e_,
                          u.northing_m - origin_n_, alt - origin_u_, std::sin(yaw / 2), std::cos(yaw / 2));
      break;
    }
  }
  if (++written_ % std::max(1, flush_every_) == 0) out_.flush();
}

void TrackFileWriter::close() {
  if (closed_) return;
  closed_ = true;
  switch (format_) {
    case TrackFormat::kGeoJson: out_ << "\n]}\n"; break;
    case TrackFormat::kKml: {
      out_ << "</Folder>\n<Placemark><name>track</name><LineString><altitudeMode>absolute</altitudeMode><coordinates>";
      for (const auto& c : kml_line_) out_ << c << ' ';
      out_ << "</coordinates></LineString></Placemark>\n</Document>\n</kml>\n";
      break;
    }
    case TrackFormat::kGpx: out_ << "</trkseg></trk>\n</gpx>\n"; break;
    case TrackFormat::kTum: break;
  }
  out_.close();
  if (!out_) throw Error("writing '" + file_.string() + "' failed (disk full?)");
}

}  // namespace skyfix
