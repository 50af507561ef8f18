#include "skyfix/sensors/io/mavlink_streams.h"

#include <algorithm>

#include "skyfix/core/base/strings.h"
#include "skyfix/core/msg/message.h"
#include "skyfix/sensors/io/mavlink_sensors.h"

namespace skyfix::mavlink {

void StreamPlan::add(std::string name, std::vector<std::uint32_t> candidates, double rate_hz) {
  Stream s;
  s.name = std::move(name);
  s.candidates = std::move(candidates);
  s.rate_hz = rate_hz;
  s_.push_back(std::move(s));
}

std::vector<Message> StreamPlan::due(Clock::time_point now, std::uint8_t target_system, std::uint8_t target_component) {
  std::vector<Message> out;
  for (Stream& s : s_) {
    if (s.rate_hz <= 0 || s.acked || s.gave_up || now < s.next_try) continue;
    if (s.tries == 3) {  // no answer: the next candidate
      s.tries = 0;
      if (++s.asking == s.candidates.size()) {
        s.gave_up = true;
        continue;
      }
    }
    ++s.tries;
    s.next_try = now + std::chrono::seconds(1);
    out.push_back(set_message_interval(target_system, target_component, s.candidates[s.asking], s.rate_hz));
  }
  return out;
}

void StreamPlan::on_ack(const Message& ack) {
  if (ack.get_int("command") != id::kCmdSetMessageInterval) return;
  // The ack does not say which message: it answers the oldest request without one.
  for (Stream& s : s_) {
    if (s.rate_hz <= 0 || s.acked || s.gave_up || s.tries == 0) continue;
    if (ack.get_int("result") == 0) {
      s.acked = true;
    } else if (++s.asking == s.candidates.size()) {
      s.gave_up = true;
    } else {
      s.tries = 0;
      s.next_try = {};
    }
    return;
  }
}

int StreamPlan::accept(std::uint32_t msgid) {
  for (std::size_t i = 0; i < s_.size(); ++i) {
    Stream& s = s_[i];
    if (std::find(s.candidates.begin(), s.candidates.end(), msgid) == s.candidates.end()) continue;
    if (s.chosen < 0) s.chosen = msgid;
    return s.chosen == msgid ? static_cast<int>(i) : -1;
  }
  return -1;
}

std::string StreamPlan::describe() const {
  std::vector<std::string> parts;
  for (const Stream& s : s_) {
    std::string p = s.name + " ";
    if (s.chosen >= 0) p += find_message(static_cast<std::uint32_t>(s.chosen))->name;
    else p += "(none heard)";
    if (s.rate_hz > 0)
      p += " asked at " + format_number(s.rate_hz) + " Hz (" +
           (s.acked ? "accepted" : s.gave_up ? "refused" : "no answer yet") + ")";
    parts.push_back(p);
  }
  return join(parts, ", ");
}

}  // namespace skyfix::mavlink
