// Outputs that other tools read: nmea_sink (an autopilot or gpsd takes skyfix as its GPS) and
// geojson_sink, kml_sink, gpx_sink, tum_sink (GIS and trajectory tools). Thin adapters over
// sensors/io/nmea.h, sensors/io/byte_stream.h and sensors/io/track_files.h.

#include <cmath>
#include <memory>

#include "skyfix/core/base/log.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/sensors/io/byte_stream.h"
#include "skyfix/sensors/io/nmea.h"
#include "skyfix/sensors/io/track_files.h"

namespace skyfix::outputs {
namespace {

// An estimate marked ok whose position is NaN or infinite is bad input to a sink (a sink
// writes estimates not ok as "no fix"): reported under the node's on_bad_input policy.
bool usable(const msg::PoseEstimate& p, Timestamp t, BadInputLog& bad) {
  if (p.status != msg::FixStatus::kOk || (std::isfinite(p.lat_deg) && std::isfinite(p.lon_deg))) return true;
  bad.report("non-finite position", "estimate at " + format_number(ns_to_seconds(t)) + " s (" + p.source + ")");
  return false;
}

class NmeaSink final : public Node {
 public:
  struct Options {
    std::string destination = "file";
    std::filesystem::path path;
    std::string host = "127.0.0.1";
    int port = 10110;
    bool gsa = true, vtg = true;
    int quality = 1;
    int satellites = 10;
    double uere_m = 1.0;
    static void declare(Schema<Options>& s) {
      s.param("destination", &Options::destination)
          .choices({"file", "udp", "tcp", "pty"})
          .doc("file: `path`; udp: datagrams to host:port (gpsd reads udp://host:port); tcp: a server on "
               "host:port that every client reads; pty: a pseudo-terminal (a serial GPS to gpsd or an autopilot), "
               "linked at `path` when set");
      s.param("path", &Options::path).writes_file().doc("file to write (destination file) or symlink to the pty (destination pty)");
      s.param("host", &Options::host).doc("udp: destination address; tcp: address to listen on");
      s.param("port", &Options::port).range(0, 65535).doc("udp: destination port; tcp: listening port (0: any free)");
      s.param("gsa", &Options::gsa).doc("also send GSA (fix mode and DOPs)");
      s.param("vtg", &Options::vtg).doc("also send VTG (course and speed)");
      s.param("quality", &Options::quality)
          .range(1, 8)
          .doc("GGA fix quality of an ok estimate (1 GPS: what most autopilots require; 6 dead reckoning)");
      s.param("satellites", &Options::satellites).range(0, 99).doc("GGA satellites in use (autopilots often want >= 6)");
      s.param("uere_m", &Options::uere_m)
          .range(0.01, 100)
          .unit("m")
          .doc("user equivalent range error: HDOP = horizontal 1-sigma / uere_m");
    }
  };
  static constexpr const char* kType = "nmea_sink";
  static void declare(ContractBuilder& c) {
    c.doc("sends estimates as NMEA 0183 (GGA, RMC, GSA, VTG) to a file, UDP, a TCP server or a pseudo-terminal")
        .description("Positions to 1e-7 minutes of arc, HDOP/VDOP from the covariance, speed and course from "
                     "consecutive estimates, time from the packet timestamp (Unix epoch, UTC). An estimate that is not "
                     "ok sends GGA quality 0 and RMC status V. See sensors/io/nmea.h.")
        .input<msg::PoseEstimate>("in", InputPolicy::kAny, "position estimates (fusion.pose, tile_matcher.fix, ...)",
                                  true)
        .input<msg::GnssFix>("gnss", InputPolicy::kAny,
                             "GNSS fixes, sent as they are (a GNSS log or a simulated receiver replayed into gpsd or an "
                             "autopilot); h_std_m and v_std_m give HDOP and VDOP, a fix_type below 2 is no fix",
                             true);
  }
  NmeaSink(const Options& o, const NodeContext& ctx)
      : o_(o), name_(ctx.name), bad_(ctx.bad_input), enc_(NmeaOptions{o.gsa, o.vtg, o.quality, o.satellites, o.uere_m, 0.5}) {}

  void open() override {
    out_ = open_byte_stream({o_.destination, o_.path, o_.host, o_.port});
    SKYFIX_LOG_INFO("{}: NMEA to {}", name_, out_->describe());
  }
  void process(const InputSet& in, Outputs&) override {
    const msg::PoseEstimate p = in.trigger_port() == 0 ? in.get<msg::PoseEstimate>(0) : as_pose(in.get<msg::GnssFix>(1));
    if (!usable(p, in.timestamp(), *bad_)) return;
    std::string bytes;
    for (const auto& s : enc_.encode(in.timestamp(), p)) bytes += s;
    out_->write(bytes);
    ++sent_;
  }
  static msg::PoseEstimate as_pose(const msg::GnssFix& f) {
    msg::PoseEstimate p;
    p.status = f.fix_type >= 2 ? msg::FixStatus::kOk : msg::FixStatus::kLost;
    p.source = "gnss";
    p.lat_deg = f.lat_deg;
    p.lon_deg = f.lon_deg;
    p.alt_m = f.alt_m;
    const double h = f.h_std_m > 0 ? f.h_std_m : 2.5, v = f.v_std_m > 0 ? f.v_std_m : 2 * h;
    p.covariance_enu = Eigen::Vector3d(h * h, h * h, v * v).asDiagonal();
    return p;
  }
  void close(Outputs&) override {
    if (out_) SKYFIX_LOG_INFO("{}: {} epochs sent, {} dropped (no reader or a slow one)", name_, sent_, out_->dropped());
  }

 private:
  Options o_;
  std::string name_;
  std::shared_ptr<BadInputLog> bad_;
  NmeaEncoder enc_;
  std::unique_ptr<ByteStream> out_;
  std::uint64_t sent_ = 0;
};

struct TrackOptions {
  std::filesystem::path path;
  std::string name = "skyfix";
  int flush_every = 100;
  static void declare(Schema<TrackOptions>& s) {
    s.param("path", &TrackOptions::path).writes_file().required().doc("output file; parent directories are created");
    s.param("name", &TrackOptions::name).doc("track / layer name written into the file");
    s.param("flush_every", &TrackOptions::flush_every).min(1).doc("flush to disk every N estimates");
  }
};

// One node type per format, sharing everything but the format and the docs.
template <TrackFormat F>
class TrackSink final : public Node {
 public:
  using Options = TrackOptions;
  static const char* const kType;
  static void declare(ContractBuilder& c) {
    c.doc(doc()).input<msg::PoseEstimate>("in", InputPolicy::kAny, "position estimates; those not ok are skipped");
    c.description("See sensors/io/track_files.h for the fields written.");
  }
  TrackSink(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name), bad_(ctx.bad_input) {}
  void open() override { w_ = std::make_unique<TrackFileWriter>(o_.path, F, o_.name, o_.flush_every); }
  void process(const InputSet& in, Outputs&) override {
    const auto& p = in.get<msg::PoseEstimate>(0);
    if (usable(p, in.timestamp(), *bad_)) w_->add(in.timestamp(), p);
  }
  void close(Outputs&) override {
    if (!w_) return;
    w_->close();
    SKYFIX_LOG_INFO("{}: wrote {} estimates to {} ({} not ok, skipped)", name_, w_->written(), o_.path.string(),
                 w_->skipped());
  }

 private:
  static const char* doc();
  Options o_;
  std::string name_;
  std::shared_ptr<BadInputLog> bad_;
  std::unique_ptr<TrackFileWriter> w_;
};

template <>
const char* const TrackSink<TrackFormat::kGeoJson>::kType = "geojson_sink";
template <>
const char* const TrackSink<TrackFormat::kKml>::kType = "kml_sink";
template <>
const char* const TrackSink<TrackFormat::kGpx>::kType = "gpx_sink";
template <>
const char* const TrackSink<TrackFormat::kTum>::kType = "tum_sink";
template <>
const char* TrackSink<TrackFormat::kGeoJson>::doc() {
  return "writes estimates as a GeoJSON FeatureCollection of Points (QGIS, ogrinfo, web maps)";
}
template <>
const char* TrackSink<TrackFormat::kKml>::doc() {
  return "writes estimates as KML placemarks and a track line (Google Earth)";
}
template <>
const char* TrackSink<TrackFormat::kGpx>::doc() {
  return "writes estimates as a GPX 1.1 track (GPS tools, OpenStreetMap editors)";
}
template <>
const char* TrackSink<TrackFormat::kTum>::doc() {
  return "writes estimates as a TUM trajectory: time, ENU metres from the first pose, heading quaternion (evo)";
}

}  // namespace
}  // namespace skyfix::outputs

SKYFIX_PLUGIN(outputs, "0.1.0", "MIT", "outputs for other tools: NMEA (gpsd, autopilots), GeoJSON, KML, GPX, TUM",
              skyfix::make_node_type<skyfix::outputs::NmeaSink>(),
              skyfix::make_node_type<skyfix::outputs::TrackSink<skyfix::TrackFormat::kGeoJson>>(),
              skyfix::make_node_type<skyfix::outputs::TrackSink<skyfix::TrackFormat::kKml>>(),
              skyfix::make_node_type<skyfix::outputs::TrackSink<skyfix::TrackFormat::kGpx>>(),
              skyfix::make_node_type<skyfix::outputs::TrackSink<skyfix::TrackFormat::kTum>>())
