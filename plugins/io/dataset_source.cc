// dataset: a dataset folder written by `skyfix simulate`, as camera, IMU, barometer, GNSS
// and ground-truth streams, all from one node.
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <map>
#include <tuple>

#include "skyfix/core/base/log.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/plugins/io/io_nodes.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/io/dataset.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix::io {
namespace {

class DatasetSource final : public Node {
 public:
  struct Options {
    std::filesystem::path path;
    bool grayscale = false;
    int max_frames = 0;
    static void declare(Schema<Options>& s) {
      s.param("path", &Options::path).required().doc("the dataset folder (holding manifest.toml)");
      s.param("grayscale", &Options::grayscale).doc("decode frames as 8-bit gray");
      s.param("max_frames", &Options::max_frames).min(0).doc("stop after this many frames (0: all)");
    }
  };
  static constexpr const char* kType = "dataset";
  static void declare(ContractBuilder& c) {
    c.doc("reads a dataset folder made by `skyfix simulate`: frames, IMU, baro, GNSS and ground truth")
        .output<msg::Image>("image", "camera frames (camera id from the manifest)")
        .output<msg::ImuSample>("imu", "gyro and accelerometer, body FRD")
        .output<msg::BaroSample>("baro", "barometric height above the ground plane")
        .output<msg::GnssFix>("gnss", "GNSS fixes (none during outages; offset during spoofing)")
        .output<msg::Attitude>("attitude", "the autopilot's attitude estimate (q_world_body, with its errors; see [ahrs])")
        .output<msg::PoseEstimate>("truth", "true position (UTM and WGS84), heading, pitch and roll, at IMU and frame times")
        .output<msg::Attitude>("truth_attitude", "true body attitude, q_world_body");
    c.description("Streams stop with the last frame when max_frames is set.");
  }
  DatasetSource(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {
    ensure_gdal_registered();  // imread may register GDAL on a source thread: do it here, once
  }

  void open() override {
    m_ = read_dataset_manifest(o_.path);
    if (!m_.rig.empty() && std::filesystem::exists(m_.rig)) {
      const auto cams = load_rig_cameras(m_.rig);
      if (auto it = cams.find(m_.camera); it != cams.end()) focal_px_ = it->second->fx();
    }
    frames_ = CsvTable::read(m_.frames);
    sensors_ = CsvTable::read(m_.sensors);
    truth_ = CsvTable::read(m_.truth);
    if (frames_.header() != std::vector<std::string>{"image", "timestamp_ns"})
      throw Error(frames_.name() + ": expected the columns image,timestamp_ns");
    for (const CsvTable* t : {&sensors_, &truth_})
      if (t->header().empty() || t->header()[0] != "timestamp_ns")
        throw Error(t->name() + ": not a skyfix dataset table (timestamp_ns must be the first column)");
    for (const char* c : {"gx", "gy", "gz", "ax", "ay", "az", "baro_alt_m", "lat", "lon", "alt_m", "h_std_m", "v_std_m"})
      scol_[c] = sensors_.require_column(c);
    for (const char* c : {"aqw", "aqx", "aqy", "aqz"})  // datasets before the [ahrs] section have none
      if (const int i = sensors_.column(c); i >= 0) scol_[c] = i;
    if (!scol_.count("aqw"))
      SKYFIX_LOG_WARN("{}: {} has no autopilot attitude (aqw..aqz): the `attitude` output stays empty; simulate the "
                   "dataset again with this version of skyfix",
                   name_, m_.sensors.string());
    for (const char* c : {"lat", "lon", "alt_m", "east_m", "north_m", "heading_deg", "qw", "qx", "qy", "qz"})
      tcol_[c] = truth_.require_column(c);
    frame_col_ = frames_.require_column("image");
    const geo::UtmCoord c = geo::to_utm({m_.origin_lat, m_.origin_lon}, m_.utm_zone);
    center_e_ = c.easting_m;
    center_n_ = c.northing_m;
    north_ = c.north;
    std::size_t nframes = frames_.rows();
    if (o_.max_frames > 0) nframes = std::min<std::size_t>(nframes, o_.max_frames);
    end_ = nframes ? time(frames_, nframes - 1) : 0;
    for (std::size_t r = 0; r < nframes; ++r) events_.push_back({time(frames_, r), 0, r});
    for (std::size_t r = 0; r < sensors_.rows(); ++r)
      if (time(sensors_, r) <= end_ || o_.max_frames == 0) events_.push_back({time(sensors_, r), 1, r});
    for (std::size_t r = 0; r < truth_.rows(); ++r)
      if (time(truth_, r) <= end_ || o_.max_frames == 0) events_.push_back({time(truth_, r), 2, r});
    std::stable_sort(events_.begin(), events_.end(),
                     [](const Event& a, const Event& b) { return std::tie(a.t, a.kind) < std::tie(b.t, b.kind); });
  }

  bool produce(Outputs& out) override {
    if (next_ >= events_.size()) return false;
    const Timestamp t = events_[next_].t;
    while (next_ < events_.size() && events_[next_].t == t) emit(events_[next_++], out);
    return next_ < events_.size();
  }

 private:
  struct Event {
    Timestamp t;
    int kind;  // 0 frame, 1 sensors row, 2 truth row
    std::size_t row;
  };
  static Timestamp time(const CsvTable& t, std::size_t r) {
    // frames.csv: image,timestamp_ns; sensors.csv and truth.csv: timestamp_ns first.
    return *t.integer(r, t.header()[0] == "timestamp_ns" ? 0 : 1);
  }
  void emit(const Event& e, Outputs& out) {
    if (e.kind == 0) {
      msg::Image img;
      const auto file = m_.frames.parent_path() / "frames" / frames_.cell(e.row, frame_col_);
      img.pixels = cv::imread(file.string(), o_.grayscale ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
      if (img.pixels.empty()) throw Error("cannot read frame '" + file.string() + "'");
      img.camera_id = m_.camera;
      img.source = file.filename().string();
      img.focal_px = focal_px_;
      out.emit("image", e.t, std::move(img));
    } else if (e.kind == 1) {
      auto v = [&](const char* c) { return sensors_.number(e.row, scol_.at(c)); };
      if (auto gx = v("gx"))
        out.emit("imu", e.t, msg::ImuSample{{*gx, *v("gy"), *v("gz")}, {*v("ax"), *v("ay"), *v("az")}});
      if (auto b = v("baro_alt_m")) out.emit("baro", e.t, msg::BaroSample{*b, 0});
      if (auto lat = v("lat")) {
        msg::GnssFix f;
        f.lat_deg = *lat;
        f.lon_deg = *v("lon");
        f.alt_m = *v("alt_m");
        f.h_std_m = v("h_std_m").value_or(0);
        f.v_std_m = v("v_std_m").value_or(0);
        out.emit("gnss", e.t, f);
      }
      if (scol_.count("aqw"))
        if (auto w = v("aqw")) out.emit("attitude", e.t, msg::Attitude{Eigen::Quaterniond(*w, *v("aqx"), *v("aqy"), *v("aqz"))});
    } else {
      auto v = [&](const char* c) { return *truth_.number(e.row, tcol_.at(c)); };
      msg::PoseEstimate p;
      p.status = msg::FixStatus::kOk;
      p.source = "truth";
      p.lat_deg = v("lat");
      p.lon_deg = v("lon");
      p.alt_m = v("alt_m");
      p.east_m = center_e_ + v("east_m");
      p.north_m = center_n_ + v("north_m");
      p.utm_zone = m_.utm_zone;
      p.north_hemisphere = north_;
      p.heading_deg = v("heading_deg");
      const Eigen::Vector3d ypr =
          geo::ypr_deg_from_attitude(Eigen::Quaterniond(v("qw"), v("qx"), v("qy"), v("qz")).normalized());
      p.pitch_deg = ypr.y(), p.roll_deg = ypr.z();
      p.covariance_enu.setZero();
      p.heading_var_deg2 = 0;
      out.emit("truth", e.t, p);
      out.emit("truth_attitude", e.t, msg::Attitude{Eigen::Quaterniond(v("qw"), v("qx"), v("qy"), v("qz"))});
    }
  }

  Options o_;
  std::string name_;
  DatasetManifest m_;
  CsvTable frames_, sensors_, truth_;
  std::map<std::string, int> scol_, tcol_;
  int frame_col_ = 0;
  std::vector<Event> events_;
  std::size_t next_ = 0;
  Timestamp end_ = 0;
  double center_e_ = 0, center_n_ = 0;
  double focal_px_ = 0;  // the rig camera's, stamped on frames
  bool north_ = true;
};

}  // namespace

NodeType dataset_source_type() { return make_node_type<DatasetSource>(); }

}  // namespace skyfix::io
