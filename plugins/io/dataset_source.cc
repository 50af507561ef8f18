// dataset: a dataset folder written by `skyfix simulate`, as camera, IMU, barometer, GNSS
// and ground-truth streams, all from one node.
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <array>
#include <optional>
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
#include "skyfix/sensors/io/merged_records.h"
#include "skyfix/sensors/io/image_folder.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix::io {
namespace {

class DatasetSource final : public Node {
 public:
  struct Options {
    std::filesystem::path path;
    bool grayscale = false;
    bool images = true;
    int max_frames = 0;
    static void declare(Schema<Options>& s) {
      s.param("path", &Options::path).reads_dir().required().doc("the dataset folder (holding manifest.toml)");
      s.param("grayscale", &Options::grayscale).doc("decode frames as 8-bit gray");
      s.param("images", &Options::images)
          .doc("read and emit the frames (false: the other sensors only, e.g. when a video_capture node plays the "
               "dataset's frames.avi as a live camera)");
      s.param("max_frames", &Options::max_frames).min(0).doc("stop after this many frames (0: all)");
    }
    void check_files(FileProblems& p) const {
      try {
        read_dataset_manifest(path);
      } catch (const Error& e) {
        p.add("path", e.what());
      }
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
  DatasetSource(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name), bad_(ctx.bad_input) {
    ensure_gdal_registered();  // decoding may register GDAL on a source thread: do it here, once
  }

  void open() override {
    m_ = read_dataset_manifest(o_.path);
    if (!m_.rig.empty() && std::filesystem::exists(m_.rig)) {
      const auto cams = load_rig_cameras(m_.rig);
      if (auto it = cams.find(m_.camera); it != cams.end()) focal_px_ = it->second->fx();
    }
    frames_ = CsvTable::read(m_.frames, ',', {}, /*lenient=*/true);
    sensors_ = CsvTable::read(m_.sensors, ',', {}, /*lenient=*/true);
    truth_ = CsvTable::read(m_.truth, ',', {}, /*lenient=*/true);
    for (const CsvTable* t : {&frames_, &sensors_, &truth_}) report_bad_lines(*t, *bad_);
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
    // Each table in time order: a row at or before the last one, or whose time does not
    // parse, is bad input.
    const CsvTable* tables[3] = {&frames_, &sensors_, &truth_};
    std::vector<MergedRecords::Record> rows[3];
    for (int k = 0; k < 3; ++k) {
      TimeOrderCheck order;
      const CsvTable& t = *tables[k];
      const int tc = t.header()[0] == "timestamp_ns" ? 0 : 1;  // frames.csv: image,timestamp_ns
      for (std::size_t r = 0; r < t.rows(); ++r) {
        const std::string where = t.name() + ":" + std::to_string(t.line(r));
        std::optional<std::int64_t> ts;
        try {
          ts = t.integer(r, tc);
        } catch (const Error&) {
        }
        if (!ts) bad_->report("row does not parse", where + ": timestamp_ns '" + t.cell(r, tc) + "'");
        else if (order.accept(*ts, *bad_, where)) rows[k].push_back({*ts, k, r});
      }
    }
    if (o_.max_frames > 0 && rows[0].size() > static_cast<std::size_t>(o_.max_frames)) rows[0].resize(o_.max_frames);
    end_ = rows[0].empty() ? 0 : rows[0].back().t;
    for (int k = 0; k < 3; ++k)
      for (const auto& e : rows[k])
        if (k == 0 || e.t <= end_ || o_.max_frames == 0) records_.add(e);
    records_.sort();
  }

  bool produce(Outputs& out) override {
    return records_.next([&](const MergedRecords::Record& r) { emit(r, out); });
  }

 private:
  // The named columns of row r (all filled and finite), or nullopt: reported unless empty.
  template <std::size_t N>
  std::optional<std::array<double, N>> cells(const CsvTable& t, const std::map<std::string, int>& col,
                                             std::size_t r, const char* output, const char* const (&names)[N]) {
    std::vector<int> cols;
    for (const char* n : names) cols.push_back(col.at(n));
    std::vector<double> v;
    if (!sensor_cells(t, r, cols, output, *bad_, v)) return std::nullopt;
    std::array<double, N> a{};
    std::copy(v.begin(), v.end(), a.begin());
    return a;
  }
  void emit(const MergedRecords::Record& e, Outputs& out) {  // stream 0 frame, 1 sensors row, 2 truth row
    if (e.stream == 0) {
      if (!o_.images) return;
      const auto file = m_.frames.parent_path() / "frames" / frames_.cell(e.index, frame_col_);
      ImageFile f = read_image_file(file, o_.grayscale ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
      if (!f.problem.empty()) return bad_->report(f.problem, file.string());
      msg::Image img;
      img.pixels = std::move(f.pixels);
      img.camera_id = m_.camera;
      img.source = file.filename().string();
      img.focal_px = focal_px_;
      out.emit("image", e.t, std::move(img));
    } else if (e.stream == 1) {
      static const char* const kImu[] = {"gx", "gy", "gz", "ax", "ay", "az"};
      static const char* const kBaro[] = {"baro_alt_m"};
      static const char* const kGnss[] = {"lat", "lon", "alt_m"};
      static const char* const kStd[] = {"h_std_m", "v_std_m"};
      static const char* const kAtt[] = {"aqw", "aqx", "aqy", "aqz"};
      if (auto v = cells(sensors_, scol_, e.index, "imu", kImu))
        out.emit("imu", e.t, msg::ImuSample{{(*v)[0], (*v)[1], (*v)[2]}, {(*v)[3], (*v)[4], (*v)[5]}});
      if (auto b = cells(sensors_, scol_, e.index, "baro", kBaro)) out.emit("baro", e.t, msg::BaroSample{(*b)[0], 0});
      if (auto g = cells(sensors_, scol_, e.index, "gnss", kGnss)) {
        msg::GnssFix f;
        f.lat_deg = (*g)[0];
        f.lon_deg = (*g)[1];
        f.alt_m = (*g)[2];
        if (auto sd = cells(sensors_, scol_, e.index, "gnss", kStd)) {
          f.h_std_m = (*sd)[0];
          f.v_std_m = (*sd)[1];
        }
        out.emit("gnss", e.t, f);
      }
      if (scol_.count("aqw"))
        if (auto q = cells(sensors_, scol_, e.index, "attitude", kAtt))
          out.emit("attitude", e.t, msg::Attitude{Eigen::Quaterniond((*q)[0], (*q)[1], (*q)[2], (*q)[3])});
    } else {
      static const char* const kTruth[] = {"lat",         "lon", "alt_m", "east_m", "north_m",
                                           "heading_deg", "qw",  "qx",    "qy",     "qz"};
      const auto v = cells(truth_, tcol_, e.index, "truth", kTruth);
      if (!v) return;
      const Eigen::Quaterniond q((*v)[6], (*v)[7], (*v)[8], (*v)[9]);
      msg::PoseEstimate p;
      p.status = msg::FixStatus::kOk;
      p.source = "truth";
      p.lat_deg = (*v)[0];
      p.lon_deg = (*v)[1];
      p.alt_m = (*v)[2];
      p.east_m = center_e_ + (*v)[3];
      p.north_m = center_n_ + (*v)[4];
      p.utm_zone = m_.utm_zone;
      p.north_hemisphere = north_;
      p.heading_deg = (*v)[5];
      const Eigen::Vector3d ypr = geo::ypr_deg_from_attitude(q.normalized());
      p.pitch_deg = ypr.y(), p.roll_deg = ypr.z();
      p.covariance_enu.setZero();
      p.heading_var_deg2 = 0;
      out.emit("truth", e.t, p);
      out.emit("truth_attitude", e.t, msg::Attitude{q});
    }
  }

  Options o_;
  std::string name_;
  DatasetManifest m_;
  CsvTable frames_, sensors_, truth_;
  std::map<std::string, int> scol_, tcol_;
  int frame_col_ = 0;
  std::shared_ptr<BadInputLog> bad_;
  MergedRecords records_;
  Timestamp end_ = 0;
  double center_e_ = 0, center_n_ = 0;
  double focal_px_ = 0;  // the rig camera's, stamped on frames
  bool north_ = true;
};

}  // namespace

NodeType dataset_source_type() { return make_node_type<DatasetSource>(); }

}  // namespace skyfix::io
