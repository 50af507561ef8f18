// What a companion asks the autopilot to stream, and which of the messages it hears it uses.
//
// Each stream (IMU, attitude, ...) has candidate messages in order of preference (IMU:
// HIGHRES_IMU, SCALED_IMU, RAW_IMU). The companion asks for the first at its rate with
// MAV_CMD_SET_MESSAGE_INTERVAL; an autopilot that refuses it (COMMAND_ACK not accepted), or
// does not answer three requests a second apart, is asked for the next. Whatever the
// autopilot sends, the first candidate heard becomes the stream's message and the others are
// ignored, so that one stream never mixes two sensors' clocks.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "skyfix/sensors/io/mavlink_messages.h"

namespace skyfix::mavlink {

class StreamPlan {
 public:
  using Clock = std::chrono::steady_clock;
  struct Stream {
    std::string name;                      // "imu"
    std::vector<std::uint32_t> candidates;  // preferred first
    double rate_hz = 0;                    // 0: not asked for (still used when it comes)
    // State.
    std::size_t asking = 0;   // index of the candidate being asked for
    int tries = 0;
    bool acked = false, gave_up = false;
    Clock::time_point next_try{};
    std::int64_t chosen = -1;  // the message id in use, -1: none heard yet
  };

  void add(std::string name, std::vector<std::uint32_t> candidates, double rate_hz);
  // The requests due now (SET_MESSAGE_INTERVAL commands to the target).
  std::vector<Message> due(Clock::time_point now, std::uint8_t target_system, std::uint8_t target_component);
  // A COMMAND_ACK for SET_MESSAGE_INTERVAL: accepted (result 0) or not.
  void on_ack(const Message& ack);
  // The stream message `msgid` belongs to, when it is the one in use (or the first heard); else
  // -1 (not a stream's, or another candidate of a stream that chose already).
  int accept(std::uint32_t msgid);
  const std::vector<Stream>& streams() const { return s_; }
  // "imu HIGHRES_IMU at 50 Hz (accepted), attitude ...": for the log.
  std::string describe() const;

 private:
  std::vector<Stream> s_;
};

}  // namespace skyfix::mavlink
