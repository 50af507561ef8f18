// The autopilot's boot clock mapped to UTC: the one place skyfix turns a MAVLink time since
// boot (time_boot_ms, or a time_usec that is not a Unix time) into a sensor timestamp.
//
//   BootClock clock(BootClock::Reference::kTimesync);
//   clock.add_timesync(tc1_ns, ts1_ns, now_ns);     // the autopilot's answer to our TIMESYNC
//   clock.add_system_time(unix_us, boot_ms);         // or SYSTEM_TIME (the autopilot's own UTC)
//   if (auto t = clock.to_utc(boot_ns)) ...          // nullopt until the first sample
//
// Two references: TIMESYNC relates the boot clock to this computer's system clock, which
// stamps the camera's frames (the usual choice on a vehicle); SYSTEM_TIME relates it to the
// autopilot's UTC from its GNSS (the choice when the companion's clock is not set, or when a
// stand-in autopilot replays a recorded flight's time). The offset is fitted as a line in boot
// time over the last `window` samples (least squares, each TIMESYNC sample weighted by its round
// trip), so a crystal's drift (tens of ppm) is followed; a boot time that goes backwards by more
// than a second is an autopilot reboot, which starts the fit again.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>

namespace skyfix::mavlink {

class BootClock {
 public:
  enum class Reference { kTimesync, kSystemTime };
  explicit BootClock(Reference r, std::size_t window = 32) : ref_(r), window_(window) {}

  Reference reference() const { return ref_; }
  // The autopilot's answer to our TIMESYNC request: tc1 its boot time (ns), ts1 our time (UTC
  // ns) it echoes, now our time at the answer. Ignored unless the reference is kTimesync.
  void add_timesync(std::int64_t tc1_ns, std::int64_t ts1_ns, std::int64_t now_ns);
  // SYSTEM_TIME: ignored unless the reference is kSystemTime, or when the autopilot has no UTC
  // (time_unix_usec 0).
  void add_system_time(std::uint64_t unix_us, std::uint32_t boot_ms);

  // UTC ns of a boot time (ns), or nullopt before the first sample.
  std::optional<std::int64_t> to_utc(std::int64_t boot_ns) const;

  std::size_t samples() const { return s_.size(); }
  double drift_ppm() const { return rate_ * 1e6; }
  double offset_s() const { return static_cast<double>(offset_) * 1e-9; }
  double last_round_trip_s() const { return rtt_s_; }
  int reboots() const { return reboots_; }

 private:
  struct Sample {
    std::int64_t boot_ns, offset_ns;
    double weight;
  };
  void add(std::int64_t boot_ns, std::int64_t utc_ns, double sigma_s);
  void fit();
  Reference ref_;
  std::size_t window_;
  std::deque<Sample> s_;
  std::int64_t ref_boot_ = 0;  // the fit's origin
  std::int64_t offset_ = 0;    // utc - boot at ref_boot_
  double rate_ = 0;            // d(offset)/d(boot)
  double rtt_s_ = 0;
  int reboots_ = 0;
};

}  // namespace skyfix::mavlink
