// The rules by which a link's receiver (udp_source) takes a datagram, and by which a sender
// injects faults for tests and trials (udp_sink `loss`, `outages`). The layout is
// sensors/io/link_datagram.h, the signature sensors/io/link_auth.h.
//
//   LinkReceiver rx("AgentState", std::move(verifier));   // no verifier: unsigned accepted
//   LinkReceipt r = rx.accept(datagram, utc_now_ns());     // strips the trailer from datagram
//   if (r.kind == LinkReceipt::kData) type->deserialize(datagram.data() + r.body.payload_offset, ...);
//   else if (r.kind == LinkReceipt::kDropped) count(r.reason, r.detail);
//   rx.lost();                                             // sequence gaps so far
#pragma once

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "skyfix/core/base/time.h"
#include "skyfix/sensors/io/link_auth.h"
#include "skyfix/sensors/io/link_datagram.h"

namespace skyfix {

struct LinkReceipt {
  enum Kind { kData, kEnd, kDropped };
  Kind kind = kDropped;
  LinkBody body;         // kData and kEnd
  std::string reason;    // kDropped: the counter ("malformed", "unsigned", "forged", "replayed", "stale", "wrong-type")
  std::string detail;    // kDropped: why, for the log
  bool unverified = false;  // signed, but this receiver has no key: taken without checking the signature
};

class LinkReceiver {
 public:
  LinkReceiver(std::string expected_type, std::optional<LinkVerifier> verifier)
      : type_(std::move(expected_type)), verifier_(std::move(verifier)) {}

  // One datagram, checked in this order: prefix (magic, version), signature (with a key: only
  // signed, verified datagrams; without: a signed one has its trailer stripped unverified),
  // body, message type. The sequence numbers of every readable datagram count the lost ones.
  // A body cut short is dropped as malformed; nothing throws.
  LinkReceipt accept(std::string& datagram, Timestamp now_utc_ns);
  std::uint64_t lost() const { return lost_; }

 private:
  std::string type_;
  std::optional<LinkVerifier> verifier_;
  std::uint32_t expected_ = 0;
  std::uint64_t lost_ = 0;
};

// Fault injection on the sending side: a datagram lost at random (probability `loss`, drawn
// from `seed`), or inside an outage window (start_s, end_s pairs, seconds after the first
// datagram's timestamp).
class LinkFaults {
 public:
  LinkFaults(double loss, std::vector<double> outages, int seed)
      : loss_(loss), outages_(std::move(outages)), rng_(std::uint64_t(seed) * 7919 + 1) {}
  struct Verdict {
    bool drop = false;
    int outage_started = -1;  // the index of the outage window this datagram opened (for a log line)
  };
  Verdict next(Timestamp t);

 private:
  double loss_;
  std::vector<double> outages_;
  std::mt19937_64 rng_;
  Timestamp first_ = kTimestampMin;
  bool in_outage_ = false;
};

}  // namespace skyfix
