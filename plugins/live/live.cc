// Live sources: a camera (or a video file, an RTSP stream, a GStreamer pipeline) and gpsd.
// Thin adapters over sensors/io/video_capture.h and sensors/io/gpsd.h. Both stamp their data
// in UTC, the time base of `[executor] clock = "utc"`: run them in the realtime executor with
// that clock (docs/deploy.md). Over 250 lines: two node types, with their declarations, docs
// and the threads that read a device without blocking the graph.
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "skyfix/core/base/log.h"
#include "skyfix/core/graph/node_type.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/sensors/camera/gray_image.h"
#include "skyfix/sensors/io/gpsd.h"
#include "skyfix/sensors/io/video_capture.h"

namespace skyfix::live {
namespace {

class VideoCaptureNode final : public Node {
 public:
  struct Options {
    std::string source = "0";
    std::string backend = "auto";
    int width = 0, height = 0;
    double fps = 0;
    std::string timestamps = "auto";
    std::string start_utc;
    std::string camera_id = "cam0";
    bool grayscale = false;
    double focal_px = 0;
    int max_frames = 0;
    static void declare(Schema<Options>& s) {
      s.param("source", &Options::source)
          .doc(
              "a V4L2 device (\"0\", \"/dev/video0\"), a video file (relative to the config file), an RTSP/HTTP "
              "URL, or a GStreamer pipeline ending in appsink (any text with '!')");
      s.param("backend", &Options::backend)
          .choices({"auto", "v4l2", "ffmpeg", "gstreamer", "mjpeg"})
          .doc(
              "OpenCV's VideoCapture backend (auto: V4L2 for a device number, GStreamer for a pipeline, else "
              "OpenCV's choice; mjpeg: OpenCV's own MJPEG AVI reader)");
      s.param("width", &Options::width)
          .range(0, 16384)
          .unit("px")
          .doc("frame width to ask the device for (0: its default)");
      s.param("height", &Options::height).range(0, 16384).unit("px").doc("frame height to ask for (0: its default)");
      s.param("fps", &Options::fps).range(0, 1000).unit("Hz").doc("frame rate to ask for (0: its default)");
      s.param("timestamps", &Options::timestamps)
          .choices({"auto", "stream", "driver", "host"})
          .doc(
              "frame times: auto = a device's driver time (V4L2 buffer time, CLOCK_MONOTONIC mapped to UTC) "
              "when it gives one, else the host clock; a file or URL: its own stream time (PTS) after start_utc; a "
              "GStreamer pipeline: its frame count at the caps' frame rate after start_utc (OpenCV 4.6 cannot read "
              "a buffer's PTS there; a live pipeline that may drop frames should use host). stream, driver, host "
              "force one (host: the clock when the frame was read, latency included)");
      s.param("start_utc", &Options::start_utc)
          .doc(
              "UTC time of stream time zero, ISO 8601 (\"2026-06-01T10:00:00Z\"); empty: the host clock at open. "
              "Used by stream timestamps");
      s.param("camera_id", &Options::camera_id).doc("the Image's camera id (which camera of the rig)");
      s.param("grayscale", &Options::grayscale).doc("convert frames to 8-bit gray");
      s.param("focal_px", &Options::focal_px)
          .min(0)
          .unit("px")
          .doc("focal length in pixels at the delivered size, carried in each Image (0: unknown)");
      s.param("max_frames", &Options::max_frames)
          .min(0)
          .doc("end after this many frames (0: at the end of the stream)");
    }
  };
  static constexpr const char* kType = "video_capture";
  static void declare(ContractBuilder& c) {
    c.doc("frames from a camera, video file, RTSP stream or GStreamer pipeline (OpenCV VideoCapture)")
        .description(
            "Opens the source in open(). Each frame is stamped in UTC (see `timestamps`); run live sources in the "
            "realtime executor with [executor] clock = \"utc\". The stream ends at the end of a file, when a "
            "device goes away (an error), or after max_frames. Frames that do not decode are counted "
            "(on_bad_input).")
        .output<msg::Image>("image", "one frame, BGR or gray");
  }
  VideoCaptureNode(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {
    // A file named relative to the config resolves against the config's folder, as path
    // parameters do; devices, URLs and pipelines are used as written.
    const std::filesystem::path file(o.source);
    const bool plain = o.source.find("://") == std::string::npos && o.source.find('!') == std::string::npos &&
                       o.source.find_first_not_of("0123456789") != std::string::npos;
    if (plain && file.is_relative() && !ctx.config_dir.empty() && std::filesystem::exists(ctx.config_dir / file))
      o_.source = (ctx.config_dir / file).lexically_normal().string();
    if (!o.start_utc.empty()) {
      auto t = parse_iso8601_utc(o.start_utc);
      if (!t) throw Error("start_utc '" + o.start_utc + "' is not an ISO 8601 UTC time such as 2026-06-01T10:00:00Z");
      start_ = *t;
    }
  }
  void open() override {
    VideoCaptureOptions v;
    v.source = o_.source;
    v.backend = o_.backend;
    v.width = o_.width;
    v.height = o_.height;
    v.fps = o_.fps;
    v.timestamps = o_.timestamps;
    v.start = start_;
    cap_ = std::make_unique<VideoCapture>(v);
    SKYFIX_LOG_INFO("video_capture '{}': {} ({})", name_, o_.source, cap_->describe());
  }
  bool produce(Outputs& out) override {
    if (o_.max_frames > 0 && count_ >= o_.max_frames) return false;
    auto f = cap_->read();
    if (!f) {
      if (cap_->is_device()) throw Error("the device '" + o_.source + "' stopped delivering frames (unplugged?)");
      SKYFIX_LOG_INFO("video_capture '{}': end of '{}' after {} frames", name_, o_.source, count_);
      return false;
    }
    msg::Image img;
    img.pixels = o_.grayscale ? gray_image(f->pixels) : f->pixels;
    img.camera_id = o_.camera_id;
    img.source = o_.source + "#" + std::to_string(count_);
    img.focal_px = o_.focal_px;
    ++count_;
    out.emit("image", f->time, std::move(img));
    return o_.max_frames == 0 || count_ < o_.max_frames;
  }

 private:
  Options o_;
  std::string name_;
  Timestamp start_ = 0;
  std::unique_ptr<VideoCapture> cap_;
  int count_ = 0;
};

class GpsdSource final : public Node {
 public:
  struct Options {
    std::string host = "127.0.0.1";
    int port = 2947;
    int min_mode = 2;
    double duration_s = 0;
    int max_fixes = 0;
    double connect_timeout_s = 10;
    double max_delay_s = 0.5;
    bool wait_for_first_fix = true;
    static void declare(Schema<Options>& s) {
      s.param("host", &Options::host).doc("where gpsd listens");
      s.param("port", &Options::port).range(1, 65535).doc("gpsd's port (gpsd -S; its default is 2947)");
      s.param("min_mode", &Options::min_mode)
          .range(1, 3)
          .doc(
              "the least TPV mode that is a fix: 2 (2D) or 3 (3D); reports below it, or without a position, are "
              "not emitted (counted in --stats as skipped)");
      s.param("duration_s", &Options::duration_s)
          .min(0)
          .unit("s")
          .doc("end after this long of wall-clock time (0: until gpsd closes the connection or the run stops)");
      s.param("max_fixes", &Options::max_fixes).min(0).doc("end after this many fixes (0: no limit)");
      s.param("max_delay_s", &Options::max_delay_s)
          .min(0)
          .unit("s")
          .doc(
              "while gpsd is silent (an outage, jamming), promise its consumers that no fix older than the last "
              "fix's time plus the wall time since, minus this, will come, so that odometry and fusion go on "
              "without GNSS; a fix that comes later than this after its time is dropped and counted. 0: no "
              "promise (consumers wait for GNSS)");
      s.param("wait_for_first_fix", &Options::wait_for_first_fix)
          .doc(
              "until the first fix, promise nothing, so consumers wait for GNSS; false: promise the system clock "
              "minus max_delay_s from the start ([executor] clock = \"utc\" on a vehicle that may boot "
              "without GNSS)");
      s.param("connect_timeout_s", &Options::connect_timeout_s)
          .min(0)
          .unit("s")
          .doc("keep trying to connect this long in open() before failing (gpsd may start after skyfix)");
    }
  };
  static constexpr const char* kType = "gpsd_source";
  static void declare(ContractBuilder& c) {
    c.doc("GNSS fixes from gpsd (its TPV reports over TCP, JSON)")
        .description(
            "Connects in open() and asks gpsd to WATCH in JSON. Each TPV report with a position and a mode of at "
            "least min_mode becomes a GnssFix at the report's UTC time (a report without a time is skipped, counted): "
            "lat, "
            "lon, altHAE (else altMSL), 1-sigma accuracy from eph/epv (gpsd's ~95 % estimates divided by 2), fix "
            "type from mode and status (RTK fixed/float). A report at or before the last one is skipped "
            "(counted). Run it in the realtime executor with [executor] clock = \"utc\".")
        .output<msg::GnssFix>("gnss", "one fix per TPV report");
  }
  GpsdSource(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name), bad_(ctx.bad_input), stop_(ctx.stop) {}
  void open() override {
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(o_.connect_timeout_s);
    while (true) {
      try {
        client_ = std::make_unique<GpsdClient>(o_.host, o_.port);
        break;
      } catch (const Error&) {
        if (std::chrono::steady_clock::now() >= give_up || (stop_ && stop_->load())) throw;
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
    }
    started_ = std::chrono::steady_clock::now();
    SKYFIX_LOG_INFO("gpsd_source '{}': connected to gpsd at {}:{}", name_, o_.host, o_.port);
  }
  bool produce(Outputs& out) override {
    while (true) {
      if (stop_ && stop_->load()) return false;
      if (o_.duration_s > 0 &&
          std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count() >= o_.duration_s)
        return false;
      auto line = client_->read_line(100);
      if (!line) {
        SKYFIX_LOG_INFO("gpsd_source '{}': gpsd closed the connection after {} fixes", name_, count_);
        return false;
      }
      if (line->empty()) {  // nothing for 100 ms: let consumers go on without GNSS
        if (o_.max_delay_s <= 0) continue;
        const Timestamp delay = seconds_to_ns(o_.max_delay_s);
        Timestamp bound = 0;
        if (count_ > 0) {
          const double since = std::chrono::duration<double>(std::chrono::steady_clock::now() - last_wall_).count();
          bound = last_ + seconds_to_ns(since) - delay;
        } else if (!o_.wait_for_first_fix) {
          bound = utc_now_ns() - delay;
        }
        if (bound <= last_ || bound <= promised_) continue;
        promised_ = bound;
        out.promise(bound);
        return true;
      }
      auto tpv = parse_gpsd_tpv(*line);
      if (!tpv) continue;  // VERSION, DEVICES, WATCH, SKY...: not fixes
      if (tpv->mode < o_.min_mode || std::isnan(tpv->lat_deg)) {
        bad_->report("TPV without a fix", "gpsd " + tpv->device);
        continue;
      }
      if (tpv->time == 0) {  // a receiver reports its first fixes before it knows the time
        bad_->report("TPV without a time", "gpsd " + tpv->device);
        continue;
      }
      const Timestamp t = tpv->time;
      if (t <= last_) {
        bad_->report(t == last_ ? "repeated TPV time" : "TPV time went backwards", "gpsd " + tpv->device);
        continue;
      }
      if (t < promised_) {
        bad_->report("TPV later than max_delay_s", "gpsd " + tpv->device);
        continue;
      }
      last_ = t;
      last_wall_ = std::chrono::steady_clock::now();
      msg::GnssFix f;
      f.lat_deg = tpv->lat_deg;
      f.lon_deg = tpv->lon_deg;
      f.alt_m = std::isfinite(tpv->alt_hae_m) ? tpv->alt_hae_m : std::isfinite(tpv->alt_msl_m) ? tpv->alt_msl_m : 0;
      f.h_std_m = std::isfinite(tpv->eph_m) ? tpv->eph_m / 2 : 0;
      f.v_std_m = std::isfinite(tpv->epv_m) ? tpv->epv_m / 2 : 0;
      f.fix_type = tpv->status == 3 ? 4 : tpv->status == 4 ? 5 : tpv->mode;
      out.emit("gnss", t, f);
      ++count_;
      return o_.max_fixes == 0 || count_ < o_.max_fixes;
    }
  }

 private:
  Options o_;
  std::string name_;
  std::shared_ptr<BadInputLog> bad_;
  const std::atomic<bool>* stop_;
  std::unique_ptr<GpsdClient> client_;
  std::chrono::steady_clock::time_point started_;
  Timestamp last_ = 0, promised_ = 0;
  std::chrono::steady_clock::time_point last_wall_;
  int count_ = 0;
};

}  // namespace
}  // namespace skyfix::live

SKYFIX_PLUGIN(live, "0.1.0", "MIT", "live sources: cameras and video (OpenCV VideoCapture), gpsd",
              skyfix::make_node_type<skyfix::live::VideoCaptureNode>(),
              skyfix::make_node_type<skyfix::live::GpsdSource>())
