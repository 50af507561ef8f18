// dataflash: an ArduPilot DataFlash log (.BIN) as IMU, barometer, GNSS, attitude and camera
// trigger streams. A thin node over sensors/io/dataflash.h.
#include <cmath>
#include <optional>

#include "skyfix/core/base/log.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/plugins/io/io_nodes.h"
#include "skyfix/sensors/io/dataflash.h"
#include "skyfix/sensors/io/mavlink_sensors.h"
#include "skyfix/sensors/io/merged_records.h"

namespace skyfix::io {
namespace {

class DataFlashSource final : public Node {
 public:
  struct Options {
    std::filesystem::path path;
    int imu_instance = 0, baro_instance = 0, gps_instance = 0;
    std::string camera_type = "auto";
    std::string clock = "utc";
    int leap_seconds = 18;
    static void declare(Schema<Options>& s) {
      s.param("path", &Options::path).reads_file().required().doc("the .BIN log");
      s.param("imu_instance", &Options::imu_instance).range(0, 9).doc("which IMU (IMU records of this instance)");
      s.param("baro_instance", &Options::baro_instance).range(0, 9).doc("which barometer");
      s.param("gps_instance", &Options::gps_instance).range(0, 9).doc("which GPS receiver");
      s.param("camera_type", &Options::camera_type)
          .choices({"auto", "CAM", "TRIG"})
          .doc("the records of camera exposures: CAM (the camera's feedback) or TRIG (the trigger); auto: CAM when "
               "the log has them, else TRIG");
      s.param("clock", &Options::clock)
          .choices({"utc", "boot"})
          .doc("timestamps: utc = the log's TimeUS mapped to UTC by its GPS week time (the median over 3D fixes; "
               "boot when the log has none, with a warning), boot = TimeUS as it is");
      s.param("leap_seconds", &Options::leap_seconds).range(0, 60).unit("s").doc("GPS - UTC at the flight's date");
    }
  };
  static constexpr const char* kType = "dataflash";
  static void declare(ContractBuilder& c) {
    c.doc("reads an ArduPilot DataFlash log (.BIN; formats and units from the log itself) as sensor streams")
        .output<msg::ImuSample>("imu", "IMU: GyrX..Z (rad/s), AccX..Z (m/s^2), body FRD")
        .output<msg::BaroSample>("baro", "BARO: Alt (m, relative to the ground at boot) and Press (Pa)")
        .output<msg::GnssFix>("gnss", "GPS: Lat, Lng, Alt (MSL, as ArduPilot logs it), HDop, NSats; Status to fix_type")
        .output<msg::Attitude>("attitude", "ATT: Roll, Pitch, Yaw (degrees) as q_world(ENU)_body(FRD)")
        .output<msg::PoseEstimate>("camera", "CAM/TRIG: each exposure with the autopilot's position and attitude then "
                                             "(image = the Img number)");
    c.description("Records missing from a log produce nothing on their output. A log cut short keeps every complete "
                  "record (reported as bad input).");
  }
  DataFlashSource(const Options& o, const NodeContext& ctx) : o_(o), bad_(ctx.bad_input) {}

  void open() override {
    log_ = DataFlash::read(o_.path);
    if (log_.truncated_at())
      bad_->report("truncated record", o_.path.string() + ": offset " + std::to_string(log_.truncated_at()));
    if (o_.clock == "utc") {
      if (auto off = log_.utc_offset_ns(o_.leap_seconds)) offset_ = *off;
      else SKYFIX_LOG_WARN("{}: no GPS fix with a week time: timestamps are boot time", o_.path.string());
    }
    const std::string cam = o_.camera_type != "auto" ? o_.camera_type : log_.type("CAM") ? "CAM" : "TRIG";
    const DataFlash::Type* types[5] = {log_.type("IMU", o_.imu_instance), log_.type("BARO", o_.baro_instance),
                                       log_.type("GPS", o_.gps_instance), log_.type("ATT"), log_.type(cam)};
    for (int port = 0; port < 5; ++port) {
      types_[port] = types[port];
      if (!types[port]) continue;
      TimeOrderCheck order;
      for (std::size_t i = 0; i < types[port]->size(); ++i) {
        const Timestamp ts = static_cast<Timestamp>(types[port]->time_us(i)) * 1000 + offset_;
        if (order.accept(ts, *bad_, where(*types[port], i))) records_.add({ts, port, i});
      }
    }
    records_.sort();
  }

  bool produce(Outputs& out) override {
    return records_.next([&](const MergedRecords::Record& r) { emit(r, out); });
  }

 private:
  std::string where(const DataFlash::Type& t, std::size_t i) const {
    return o_.path.string() + ": " + t.name + " record " + std::to_string(i);
  }
  double v(const DataFlash::Type& t, std::size_t i, const char* f) const { return t.has(f) ? t.value(i, f) : NAN; }
  void emit(const MergedRecords::Record& r, Outputs& out) {
    const DataFlash::Type& t = *types_[r.stream];
    const std::size_t i = r.index;
    switch (r.stream) {
      case 0: {
        msg::ImuSample s{{v(t, i, "GyrX"), v(t, i, "GyrY"), v(t, i, "GyrZ")}, {v(t, i, "AccX"), v(t, i, "AccY"), v(t, i, "AccZ")}};
        if (!s.gyro_radps.allFinite() || !s.accel_mps2.allFinite()) return bad_->report("non-finite value", where(t, i));
        return out.emit("imu", r.t, s);
      }
      case 1: {
        const double press = v(t, i, "Press");
        return out.emit("baro", r.t, msg::BaroSample{v(t, i, "Alt"), std::isfinite(press) ? press : 0});
      }
      case 2: {
        msg::GnssFix f;
        f.lat_deg = v(t, i, "Lat");
        f.lon_deg = v(t, i, "Lng");
        f.alt_m = v(t, i, "Alt");
        const double status = v(t, i, "Status");
        f.fix_type = std::isfinite(status) ? mavlink::fix_type_from_gps_fix_type(static_cast<int>(status)) : 0;
        f.num_sats = std::isfinite(v(t, i, "NSats")) ? static_cast<int>(v(t, i, "NSats")) : 0;
        if (!std::isfinite(f.lat_deg) || !std::isfinite(f.lon_deg)) return bad_->report("non-finite value", where(t, i));
        return out.emit("gnss", r.t, f);
      }
      case 3: {
        const double roll = v(t, i, "Roll"), pitch = v(t, i, "Pitch"), yaw = v(t, i, "Yaw");
        if (!std::isfinite(roll) || !std::isfinite(pitch) || !std::isfinite(yaw))
          return bad_->report("non-finite value", where(t, i));
        return out.emit("attitude", r.t, msg::Attitude{geo::attitude_from_ypr_deg(yaw, pitch, roll)});
      }
      case 4: {
        msg::PoseEstimate p;
        p.status = msg::FixStatus::kOk;
        p.source = t.name;
        p.image = std::isfinite(v(t, i, "Img")) ? std::to_string(static_cast<long long>(v(t, i, "Img"))) : "";
        p.lat_deg = v(t, i, "Lat");
        p.lon_deg = v(t, i, "Lng");
        p.alt_m = v(t, i, "Alt");
        p.heading_deg = v(t, i, "Yaw");
        p.pitch_deg = v(t, i, "Pitch");
        p.roll_deg = v(t, i, "Roll");
        return out.emit("camera", r.t, p);
      }
    }
  }

  Options o_;
  std::shared_ptr<BadInputLog> bad_;
  DataFlash log_;
  const DataFlash::Type* types_[5] = {nullptr, nullptr, nullptr, nullptr, nullptr};
  Timestamp offset_ = 0;
  MergedRecords records_;
};

}  // namespace

NodeType dataflash_source_type() { return make_node_type<DataFlashSource>(); }

}  // namespace skyfix::io
