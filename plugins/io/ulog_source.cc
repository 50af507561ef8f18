// ulog: a PX4 flight log as IMU, barometer, GNSS and attitude streams.
#include <algorithm>
#include <tuple>

#include "skyfix/core/geo/frames.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/plugins/io/io_nodes.h"
#include "skyfix/sensors/io/ulog.h"

namespace skyfix::io {
namespace {

class ULogSource final : public Node {
 public:
  struct Options {
    std::filesystem::path path;
    std::string imu_topic = "sensor_combined";
    std::string baro_topic = "vehicle_air_data";
    std::string gnss_topic = "vehicle_gps_position";
    std::string attitude_topic = "vehicle_attitude";
    int instance = 0;
    static void declare(Schema<Options>& s) {
      s.param("path", &Options::path).required().doc("the .ulg file");
      s.param("imu_topic", &Options::imu_topic).doc("topic with gyro_rad[3] and accelerometer_m_s2[3] (body FRD)");
      s.param("baro_topic", &Options::baro_topic).doc("topic with baro_alt_meter and baro_pressure_pa");
      s.param("gnss_topic", &Options::gnss_topic)
          .doc("topic with lat/lon (1e-7 deg) and alt (mm), e.g. vehicle_gps_position or sensor_gps");
      s.param("attitude_topic", &Options::attitude_topic)
          .doc("topic with q[4] (FRD -> NED), e.g. vehicle_attitude or vehicle_attitude_groundtruth");
      s.param("instance", &Options::instance).range(0, 255).doc("multi-instance id of the topics");
    }
  };
  static constexpr const char* kType = "ulog";
  static void declare(ContractBuilder& c) {
    c.doc("reads a PX4 ULog flight log (formats from the log itself) as sensor streams")
        .output<msg::ImuSample>("imu", "gyro and accelerometer, body FRD")
        .output<msg::BaroSample>("baro", "barometric altitude and pressure")
        .output<msg::GnssFix>("gnss", "GNSS fixes (fix_type below 2 is still emitted, with its fix_type)")
        .output<msg::Attitude>("attitude", "the estimator's attitude as q_world(ENU)_body(FRD)");
    c.description("Timestamps are the log's microseconds since boot, in nanoseconds. Topics missing from a log "
                  "simply produce nothing on their output.");
  }
  ULogSource(const Options& o, const NodeContext&) : o_(o) {}

  void open() override {
    log_ = ULog::read(o_.path);
    auto add = [&](const std::string& topic, int port) {
      if (const ULog::Topic* t = log_.topic(topic, o_.instance)) {
        topics_[port] = t;
        for (std::size_t i = 0; i < t->size(); ++i)
          events_.push_back({static_cast<Timestamp>(t->timestamp_us(i)) * 1000, port, i});
      }
    };
    add(o_.imu_topic, 0);
    add(o_.baro_topic, 1);
    add(o_.gnss_topic, 2);
    add(o_.attitude_topic, 3);
    std::stable_sort(events_.begin(), events_.end(), [](const Event& a, const Event& b) {
      return std::tie(a.t, a.port) < std::tie(b.t, b.port);
    });
  }

  bool produce(Outputs& out) override {
    if (next_ >= events_.size()) return false;
    const Timestamp t = events_[next_].t;
    int last_port = -1;
    while (next_ < events_.size() && events_[next_].t == t) {
      const Event& e = events_[next_++];
      if (e.port == last_port) continue;  // two samples of one topic at one time: keep the first
      last_port = e.port;
      emit(e, out);
    }
    return next_ < events_.size();
  }

 private:
  struct Event {
    Timestamp t;
    int port;
    std::size_t i;
  };
  void emit(const Event& e, Outputs& out) {
    const ULog::Topic& t = *topics_[e.port];
    switch (e.port) {
      case 0:
        out.emit("imu", e.t,
                 msg::ImuSample{{t.value(e.i, "gyro_rad[0]"), t.value(e.i, "gyro_rad[1]"), t.value(e.i, "gyro_rad[2]")},
                                {t.value(e.i, "accelerometer_m_s2[0]"), t.value(e.i, "accelerometer_m_s2[1]"),
                                 t.value(e.i, "accelerometer_m_s2[2]")}});
        break;
      case 1:
        out.emit("baro", e.t, msg::BaroSample{t.value(e.i, "baro_alt_meter"), t.value(e.i, "baro_pressure_pa")});
        break;
      case 2: {
        msg::GnssFix f;
        f.lat_deg = t.value(e.i, "lat") * 1e-7;
        f.lon_deg = t.value(e.i, "lon") * 1e-7;
        f.alt_m = (t.has("alt_ellipsoid") ? t.value(e.i, "alt_ellipsoid") : t.value(e.i, "alt")) * 1e-3;
        if (t.has("eph")) f.h_std_m = t.value(e.i, "eph");
        if (t.has("epv")) f.v_std_m = t.value(e.i, "epv");
        if (t.has("fix_type")) f.fix_type = static_cast<int>(t.value(e.i, "fix_type"));
        if (t.has("satellites_used")) f.num_sats = static_cast<int>(t.value(e.i, "satellites_used"));
        out.emit("gnss", e.t, f);
        break;
      }
      case 3:
        out.emit("attitude", e.t,
                 msg::Attitude{geo::attitude_from_px4(t.value(e.i, "q[0]"), t.value(e.i, "q[1]"), t.value(e.i, "q[2]"),
                                                      t.value(e.i, "q[3]"))});
        break;
    }
  }

  Options o_;
  ULog log_;
  const ULog::Topic* topics_[4] = {nullptr, nullptr, nullptr, nullptr};
  std::vector<Event> events_;
  std::size_t next_ = 0;
};

}  // namespace

NodeType ulog_source_type() { return make_node_type<ULogSource>(); }

}  // namespace skyfix::io
