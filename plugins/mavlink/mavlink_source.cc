// mavlink_source: IMU, attitude, barometer and GNSS from an autopilot over MAVLink. A thin node
// over sensors/io/mavlink_link.h (the link), mavlink_clock.h (boot time to UTC),
// mavlink_streams.h (what to ask for) and mavlink_sensors.h (what the messages mean).
#include <chrono>
#include <map>
#include <optional>

#include "skyfix/core/base/log.h"
#include "skyfix/core/graph/node_type.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/plugins/mavlink/mavlink_nodes.h"
#include "skyfix/sensors/io/mavlink_clock.h"
#include "skyfix/sensors/io/mavlink_link.h"
#include "skyfix/sensors/io/mavlink_sensors.h"
#include "skyfix/sensors/io/mavlink_streams.h"

namespace skyfix::mavlink {
namespace {

using Clock = std::chrono::steady_clock;

class MavlinkSource final : public Node {
 public:
  struct Options : LinkNodeOptions {
    int target_system = 0;
    int target_component = 1;
    std::string clock = "timesync";
    double imu_hz = 50, attitude_hz = 50, baro_hz = 10, gnss_hz = 5, position_hz = 0;
    bool request_rates = true;
    double ground_pressure_pa = 0;
    double reorder_s = 0.1;
    double max_delay_s = 0.5;
    double wait_s = 30;
    double duration_s = 0;
    double end_after_s = 0;
    void validate(std::vector<std::string>& problems) const { validate_link(problems); }
    static void declare(Schema<Options>& s) {
      LinkNodeOptions::declare_fields(s);
      s.param("target_system", &Options::target_system)
          .range(0, 255)
          .doc("the autopilot's system id (0: the first autopilot whose HEARTBEAT is heard)");
      s.param("target_component", &Options::target_component).range(0, 255).doc("the autopilot's component id (1: MAV_COMP_ID_AUTOPILOT1)");
      s.param("clock", &Options::clock)
          .choices({"timesync", "system_time"})
          .doc("how the autopilot's boot time becomes UTC: timesync = against this computer's clock (TIMESYNC, "
               "asked for each second; the camera's frames are stamped by this clock), system_time = the "
               "autopilot's own UTC from its GNSS (SYSTEM_TIME; a stand-in replaying a recorded flight)");
      s.param("imu_hz", &Options::imu_hz).range(0, 1000).unit("Hz").doc("IMU rate to ask for (HIGHRES_IMU, else SCALED_IMU, else RAW_IMU; 0: ask for none)");
      s.param("attitude_hz", &Options::attitude_hz).range(0, 1000).unit("Hz").doc("attitude rate to ask for (ATTITUDE_QUATERNION, else ATTITUDE)");
      s.param("baro_hz", &Options::baro_hz).range(0, 1000).unit("Hz").doc("SCALED_PRESSURE rate to ask for");
      s.param("gnss_hz", &Options::gnss_hz).range(0, 100).unit("Hz").doc("GPS_RAW_INT rate to ask for");
      s.param("position_hz", &Options::position_hz).range(0, 100).unit("Hz").doc("GLOBAL_POSITION_INT (the autopilot's own estimate) rate to ask for");
      s.param("request_rates", &Options::request_rates)
          .doc("ask for the rates with MAV_CMD_SET_MESSAGE_INTERVAL (false: take what the autopilot streams, e.g. "
               "ArduPilot's SRn_ parameters)");
      s.param("ground_pressure_pa", &Options::ground_pressure_pa)
          .min(0)
          .unit("Pa")
          .doc("the pressure at the ground, height zero of the baro output (0: the first SCALED_PRESSURE, as an "
               "autopilot zeroes its barometer at boot on the ground; 101325: heights above the ISA sea level)");
      s.param("reorder_s", &Options::reorder_s)
          .range(0, 5)
          .unit("s")
          .doc("hold samples this long (sensor time) to emit every stream in time order: messages of different "
               "kinds come with different delays; a sample later than this is dropped and counted");
      s.param("max_delay_s", &Options::max_delay_s)
          .min(0)
          .unit("s")
          .doc("while the link is silent, promise consumers that nothing older than the last sample plus the wall "
               "time since, minus this, will come, so the graph goes on (0: no promise)");
      s.param("wait_s", &Options::wait_s)
          .min(0)
          .unit("s")
          .doc("in the first produce(), wait this long for the autopilot's HEARTBEAT and the first clock sample "
               "before failing with what was missing");
      s.param("duration_s", &Options::duration_s).min(0).unit("s").doc("end after this long of wall time (0: until stopped)");
      s.param("end_after_s", &Options::end_after_s)
          .min(0)
          .unit("s")
          .doc("end when no sensor sample has come for this long of wall time, once samples have come (a stand-in "
               "autopilot that has played its flight; 0: never, as on a vehicle)");
    }
  };
  static constexpr const char* kType = "mavlink_source";
  static void declare(ContractBuilder& c) {
    c.doc("IMU, attitude, barometer and GNSS from an autopilot (ArduPilot, PX4) over MAVLink")
        .description(
            "Opens the link (udpin:, udpout:, tcp:, tcpin:, /dev/ttyX:BAUD) in open(); in the first produce() sends "
            "skyfix's HEARTBEAT (an onboard controller, 1 Hz from then on), asks for the streams' rates and waits for "
            "the autopilot and its clock. Sensor times are the messages' own times since the autopilot's boot, "
            "mapped to UTC by `clock`, so run it with the realtime executor. Garbage, bad CRCs, unsigned packets "
            "on a link that requires signing, forged, replayed and stale signatures go through on_bad_input, "
            "each under its reason. See docs/deploy.md, \"An autopilot over MAVLink\".")
        .output<msg::ImuSample>("imu", "gyro and accelerometer, body FRD")
        .output<msg::Attitude>("attitude", "the autopilot's attitude as q_world(ENU)_body(FRD)")
        .output<msg::BaroSample>("baro", "height above the ground pressure (standard atmosphere) and the pressure")
        .output<msg::GnssFix>("gnss", "GPS_RAW_INT fixes (ellipsoidal height when the autopilot gives alt_ellipsoid)")
        .output<msg::GnssFix>("position", "GLOBAL_POSITION_INT: the autopilot's own fused position (MSL altitude)");
  }
  MavlinkSource(const Options& o, const NodeContext& ctx)
      : o_(o), name_(ctx.name), bad_(ctx.bad_input), stop_(ctx.stop),
        clock_(o.clock == "timesync" ? BootClock::Reference::kTimesync : BootClock::Reference::kSystemTime) {
    const double r = o.request_rates ? 1 : 0;
    plan_.add("imu", {id::kHighresImu, id::kScaledImu, id::kRawImu}, r * o.imu_hz);
    plan_.add("attitude", {id::kAttitudeQuaternion, id::kAttitude}, r * o.attitude_hz);
    plan_.add("baro", {id::kScaledPressure}, r * o.baro_hz);
    plan_.add("gnss", {id::kGpsRawInt}, r * o.gnss_hz);
    plan_.add("position", {id::kGlobalPositionInt}, r * o.position_hz);
    plan_.add("clock", {o.clock == "timesync" ? id::kTimesync : id::kSystemTime},
              o.clock == "timesync" ? 0 : r * 1);
  }

  void open() override {
    link_ = Link::shared(o_.link_options(), true);
    link_->on_drop = [bad = bad_, where = link_->describe()](Drop d) { bad->report(to_string(d), where); };
    SKYFIX_LOG_INFO("{}: MAVLink on {}{}", name_, link_->describe(), link_->signing() ? ", signed" : "");
  }

  bool produce(Outputs& out) override {
    if (!started_) start();
    while (true) {
      if (stop_ && stop_->load()) return false;
      if (o_.duration_s > 0 && seconds_since(started_at_) >= o_.duration_s) return false;
      if (o_.end_after_s > 0 && used_ > 0 && pending_.empty() && seconds_since(last_sample_wall_) >= o_.end_after_s) {
        SKYFIX_LOG_INFO("{}: no sample for {} s: the stream ends", name_, format_number(o_.end_after_s));
        return false;
      }
      service();
      if (auto t = ready()) {
        emit(*t, out);
        return true;
      }
      if (auto r = link_->receive(20, utc_now_ns())) {
        handle(*r);
        continue;
      }
      if (promise_if_silent(out)) return true;
    }
  }

  void close(Outputs& out) override {
    while (!pending_.empty()) emit(pending_.begin()->first, out);
    if (!link_) return;
    SKYFIX_LOG_INFO("{}: {} messages used, {} dropped on the link; streams: {}; clock: {} ({} samples, offset {} s, "
                    "drift {:.1f} ppm, {} reboots)",
                    name_, used_, link_->drops_total(), plan_.describe(), o_.clock, clock_.samples(),
                    clock_.offset_s(), clock_.drift_ppm(), clock_.reboots());
  }

 private:
  static double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

  // Announce ourselves, ask for the streams, and wait for the autopilot and its clock.
  void start() {
    started_ = true;
    started_at_ = Clock::now();
    while (target_ == 0 || clock_.samples() == 0) {
      if (stop_ && stop_->load()) return;
      if (seconds_since(started_at_) > o_.wait_s)
        throw Error("mavlink_source '" + name_ + "': " + (target_ == 0 ? "no autopilot HEARTBEAT" : missing_clock()) +
                    " on " + link_->describe() + " in " + format_number(o_.wait_s) +
                    " s (is the autopilot connected and streaming to this port? its sysid? raise wait_s)");
      service();
      if (auto r = link_->receive(20, utc_now_ns())) handle(*r);
    }
    SKYFIX_LOG_INFO("{}: autopilot {} heard; its boot clock is {} s behind UTC", name_, target_, clock_.offset_s());
  }

  std::string missing_clock() const {
    return o_.clock == "timesync" ? "no TIMESYNC answer" : "no SYSTEM_TIME with a UTC time (has the autopilot a GNSS fix?)";
  }

  // Heartbeat, rate requests, time sync: what is due now.
  void service() {
    const std::int64_t now = utc_now_ns();
    link_->heartbeat_if_due(now);
    if (target_ == 0) return;
    for (const Message& m : plan_.due(Clock::now(), target_, static_cast<std::uint8_t>(o_.target_component)))
      link_->send(m, now);
    const auto t = Clock::now();
    if (o_.clock == "timesync" && t >= next_timesync_) {
      next_timesync_ = t + (clock_.samples() < 4 ? std::chrono::milliseconds(200) : std::chrono::milliseconds(1000));
      link_->send(timesync_request(now), now);
    }
  }

  void handle(const Received& r) {
    const Message& m = r.message;
    const std::uint32_t msg_id = m.id();
    if (msg_id == id::kHeartbeat) {
      // An autopilot (not a GCS, MAV_TYPE_GCS = 6, nor another onboard computer = 18).
      const auto type = m.get_int("type");
      if (target_ == 0 && type != 6 && type != 18 && m.get_int("autopilot") != 8 &&
          (o_.target_system == 0 || o_.target_system == r.header.sysid))
        target_ = r.header.sysid;
      return;
    }
    if (target_ != 0 && r.header.sysid != target_) return;  // another vehicle on the link
    if (msg_id == id::kCommandAck) return plan_.on_ack(m);
    if (msg_id == id::kTimesync) {
      const std::int64_t now = utc_now_ns();
      if (m.get_int("tc1") != 0) {  // the answer to ours
        clock_.add_timesync(m.get_int("tc1"), m.get_int("ts1"), now);
      } else {  // the autopilot's own request (PX4 and ArduPilot time their companions): answered
        Message answer = Message::make("TIMESYNC");
        answer.set_int("tc1", now);
        answer.set_int("ts1", m.get_int("ts1"));
        answer.set("target_system", r.header.sysid);
        answer.set("target_component", r.header.compid);
        link_->send(answer, now);
      }
      return;
    }
    if (msg_id == id::kSystemTime) {
      clock_.add_system_time(m.get_uint("time_unix_usec"), static_cast<std::uint32_t>(m.get_int("time_boot_ms")));
      return;
    }
    const int stream = plan_.accept(msg_id);
    if (stream < 0 || stream > 4) return;
    const auto st = sample_time(m);
    if (!st) return;
    const std::optional<std::int64_t> t = st->unix_time ? std::optional<std::int64_t>(st->ns) : clock_.to_utc(st->ns);
    if (!t) return;
    queue(stream, *t, m);
  }

  void queue(int stream, Timestamp t, const Message& m) {
    if (t <= emitted_) {
      bad_->report("later than reorder_s", std::string(m.name()) + " " + format_number(ns_to_seconds(emitted_ - t)) +
                                               " s behind the stream");
      return;
    }
    std::optional<Packet> p;
    switch (stream) {
      case 0:
        if (auto s = imu_from(m)) p = Packet::make(t, *s);
        break;
      case 1:
        if (auto a = attitude_from(m)) p = Packet::make(t, *a);
        break;
      case 2:
        if (ground_pa_ == 0) ground_pa_ = o_.ground_pressure_pa > 0 ? o_.ground_pressure_pa : m.get("press_abs") * 100;
        p = Packet::make(t, baro_from(m, ground_pa_));
        break;
      case 3: {
        bool ellipsoidal = true;
        p = Packet::make(t, gnss_from_gps_raw(m, &ellipsoidal));
        if (!ellipsoidal && !warned_msl_) {
          warned_msl_ = true;
          SKYFIX_LOG_WARN("{}: GPS_RAW_INT without alt_ellipsoid: its MSL altitude is used as the height", name_);
        }
        break;
      }
      case 4: p = Packet::make(t, gnss_from_global_position(m)); break;
    }
    if (!p) {
      bad_->report("unusable values", std::string(m.name()) + " (non-finite, or not updated)");
      return;
    }
    newest_ = std::max(newest_, t);
    last_sample_wall_ = Clock::now();
    pending_.emplace(t, std::make_pair(static_cast<std::size_t>(stream), std::move(*p)));  // stream i: output i
    ++used_;
  }

  // The oldest pending time once every stream has had reorder_s to catch up: reorder_s of
  // sensor time behind the newest sample, or reorder_s of wall time without a sample (the
  // autopilot went silent: what is held goes out).
  std::optional<Timestamp> ready() const {
    if (pending_.empty()) return std::nullopt;
    const Timestamp t = pending_.begin()->first;
    if (newest_ - t < seconds_to_ns(o_.reorder_s) && seconds_since(last_sample_wall_) < o_.reorder_s) return std::nullopt;
    return t;
  }

  void emit(Timestamp t, Outputs& out) {
    std::vector<bool> used(5, false);
    auto range = pending_.equal_range(t);
    for (auto it = range.first; it != range.second; ++it) {
      const std::size_t port = it->second.first;
      if (used[port]) {
        bad_->report("repeated timestamp", std::to_string(t));
        continue;
      }
      used[port] = true;
      out.emit(port, std::move(it->second.second));
    }
    pending_.erase(range.first, range.second);
    emitted_ = t;
    last_emit_wall_ = Clock::now();
  }

  bool promise_if_silent(Outputs& out) {
    if (o_.max_delay_s <= 0 || emitted_ == kTimestampMin || seconds_since(last_emit_wall_) < 0.1) return false;
    const Timestamp bound = emitted_ + seconds_to_ns(seconds_since(last_emit_wall_) - o_.max_delay_s);
    if (bound <= promised_ || bound <= emitted_) return false;
    if (!pending_.empty() && bound >= pending_.begin()->first) return false;
    promised_ = bound;
    out.promise(bound);
    return true;
  }

  Options o_;
  std::string name_;
  std::shared_ptr<BadInputLog> bad_;
  const std::atomic<bool>* stop_;
  std::shared_ptr<Link> link_;
  BootClock clock_;
  StreamPlan plan_;
  std::uint8_t target_ = 0;
  bool started_ = false, warned_msl_ = false;
  Clock::time_point started_at_, last_emit_wall_, last_sample_wall_, next_timesync_{};
  double ground_pa_ = 0;
  std::multimap<Timestamp, std::pair<std::size_t, Packet>> pending_;
  Timestamp newest_ = kTimestampMin, emitted_ = kTimestampMin, promised_ = kTimestampMin;
  std::uint64_t used_ = 0;
};

}  // namespace

NodeType mavlink_source_type() { return make_node_type<MavlinkSource>(); }

}  // namespace skyfix::mavlink
