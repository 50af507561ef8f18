// ulog: a PX4 flight log as IMU, barometer, GNSS and attitude streams.
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <tuple>

#include "skyfix/core/geo/frames.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/plugins/io/io_nodes.h"
#include "skyfix/sensors/io/merged_records.h"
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
      s.param("path", &Options::path).reads_file().required().doc("the .ulg file");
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
  ULogSource(const Options& o, const NodeContext& ctx) : o_(o), bad_(ctx.bad_input) {}

  void open() override {
    log_ = ULog::read(o_.path);
    if (log_.truncated_at())
      bad_->report("truncated record", o_.path.string() + ": offset " + std::to_string(log_.truncated_at()) +
                                           " (the log ends inside a message; everything before it is read)");
    auto add = [&](const std::string& topic, int port) {
      if (const ULog::Topic* t = log_.topic(topic, o_.instance)) {
        topics_[port] = t;
        TimeOrderCheck order;  // per topic: a sample at or before the last one is bad input
        for (std::size_t i = 0; i < t->size(); ++i) {
          const Timestamp ts = static_cast<Timestamp>(t->timestamp_us(i)) * 1000;
          if (order.accept(ts, *bad_, where(*t, i))) records_.add({ts, port, i});
        }
      }
    };
    add(o_.imu_topic, 0);
    add(o_.baro_topic, 1);
    add(o_.gnss_topic, 2);
    add(o_.attitude_topic, 3);
    records_.sort();
  }

  bool produce(Outputs& out) override {
    return records_.next([&](const MergedRecords::Record& r) { emit(r, out); });
  }

 private:
  std::string where(const ULog::Topic& t, std::size_t i) const {
    return o_.path.string() + ": " + t.name + " sample " + std::to_string(i);
  }
  // The fields of sample i, or nullopt (reported) when one is NaN or infinite.
  template <std::size_t N>
  std::optional<std::array<double, N>> values(const ULog::Topic& t, std::size_t i, const char* const (&fields)[N]) {
    std::array<double, N> v;
    for (std::size_t k = 0; k < N; ++k) {
      v[k] = t.value(i, fields[k]);
      if (!std::isfinite(v[k])) {
        bad_->report("non-finite value", where(t, i) + ": " + fields[k]);
        return std::nullopt;
      }
    }
    return v;
  }
  void emit(const MergedRecords::Record& e, Outputs& out) {  // stream: the output port
    const ULog::Topic& t = *topics_[e.stream];
    static const char* const kImu[] = {"gyro_rad[0]",           "gyro_rad[1]",           "gyro_rad[2]",
                                       "accelerometer_m_s2[0]", "accelerometer_m_s2[1]", "accelerometer_m_s2[2]"};
    static const char* const kBaro[] = {"baro_alt_meter", "baro_pressure_pa"};
    static const char* const kGnss[] = {"lat", "lon"};
    static const char* const kQ[] = {"q[0]", "q[1]", "q[2]", "q[3]"};
    switch (e.stream) {
      case 0:
        if (auto v = values(t, e.index, kImu))
          out.emit("imu", e.t, msg::ImuSample{{(*v)[0], (*v)[1], (*v)[2]}, {(*v)[3], (*v)[4], (*v)[5]}});
        break;
      case 1:
        if (auto v = values(t, e.index, kBaro)) out.emit("baro", e.t, msg::BaroSample{(*v)[0], (*v)[1]});
        break;
      case 2: {
        const auto ll = values(t, e.index, kGnss);
        if (!ll) break;
        msg::GnssFix f;
        f.lat_deg = (*ll)[0] * 1e-7;
        f.lon_deg = (*ll)[1] * 1e-7;
        f.alt_m = (t.has("alt_ellipsoid") ? t.value(e.index, "alt_ellipsoid") : t.value(e.index, "alt")) * 1e-3;
        if (t.has("eph")) f.h_std_m = t.value(e.index, "eph");
        if (t.has("epv")) f.v_std_m = t.value(e.index, "epv");
        if (t.has("fix_type")) f.fix_type = static_cast<int>(t.value(e.index, "fix_type"));
        if (t.has("satellites_used")) f.num_sats = static_cast<int>(t.value(e.index, "satellites_used"));
        out.emit("gnss", e.t, f);
        break;
      }
      case 3:
        if (auto q = values(t, e.index, kQ))
          out.emit("attitude", e.t, msg::Attitude{geo::attitude_from_px4((*q)[0], (*q)[1], (*q)[2], (*q)[3])});
        break;
    }
  }

  Options o_;
  ULog log_;
  const ULog::Topic* topics_[4] = {nullptr, nullptr, nullptr, nullptr};
  MergedRecords records_;
  std::shared_ptr<BadInputLog> bad_;
};

}  // namespace

NodeType ulog_source_type() { return make_node_type<ULogSource>(); }

}  // namespace skyfix::io
