// One MAVLink link: a transport (mavlink_transport.h), the framing and signing
// (mavlink_frame.h), and what was dropped and why. mavlink_source and mavlink_sink are thin
// nodes over it.
//
//   Link link({.url = "udpin:127.0.0.1:14550", .key_file = "fc.key", .require_signing = true});
//   while (auto r = link.receive(100, utc_now_ns())) handle(r->message);
//   link.send(Message::make("HEARTBEAT"), utc_now_ns());
//
// One link per URL in a process: mavlink_source and mavlink_sink on the same URL share it
// (Link::shared), since an autopilot has one serial port or one UDP peer for its companion.
// Sending is safe from several threads; one node receives.
//
// With a key, every packet sent is signed (MAVLink 2 signing, link id `link_id`); with
// require_signing, an unsigned packet is dropped (kUnsigned), as ArduPilot drops them once
// signing is set up. A signed packet is checked against the key whether signing is required or
// not: a packet signed with another key is never delivered.
#pragma once

#include <array>
#include <chrono>
#include <mutex>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "skyfix/sensors/io/mavlink_frame.h"
#include "skyfix/sensors/io/mavlink_transport.h"

namespace skyfix::mavlink {

// MAVLink's ids for what skyfix is on the link: an onboard computer of system 1 by default.
constexpr std::uint8_t kCompOnboardComputer = 191;

struct LinkOptions {
  std::string url = "udpin:127.0.0.1:14550";
  std::filesystem::path key_file;  // empty: no signing
  bool require_signing = false;
  std::uint8_t link_id = 1;
  std::uint8_t sysid = 1;
  std::uint8_t compid = kCompOnboardComputer;
};

struct Received {
  Message message;
  Header header;
  int version = 2;
  bool is_signed = false;
};

class Link {
 public:
  // The process's link for o.url, opened on first use. Throws Error when another node opened the
  // same URL with other settings (key, ids), or when `reader` and the URL already has one.
  static std::shared_ptr<Link> shared(const LinkOptions& o, bool reader);

  explicit Link(const LinkOptions& o);
  // For tests: a link over a transport made elsewhere.
  Link(const LinkOptions& o, std::unique_ptr<Transport> t);

  // The next good message, waiting up to timeout_ms for bytes; nullopt when none came. Drops
  // on the way are counted and handed to on_drop. Throws Error when the link closed.
  std::optional<Received> receive(int timeout_ms, std::int64_t now_utc_ns);
  // Frames (sequence numbers per link), signs with a key, and writes. Thread-safe.
  void send(const Message& m, std::int64_t now_utc_ns);
  // skyfix's HEARTBEAT (an onboard controller) at 1 Hz of wall time, whoever calls it.
  void heartbeat_if_due(std::int64_t now_utc_ns);

  // Called for every drop, with the reason (the source passes it to its bad-input policy).
  std::function<void(Drop)> on_drop;
  const std::array<std::uint64_t, kDropKinds>& drops() const { return drops_; }
  std::uint64_t drops_total() const;
  std::uint64_t received() const { return received_; }
  std::uint64_t sent() const { return sent_; }
  std::uint64_t send_dropped() const { return transport_->dropped(); }
  std::string describe() const { return transport_->describe(); }
  bool signing() const { return signer_.has_value(); }

 private:
  void count(Drop d);
  void flush_parser_drops();
  std::optional<Received> next_good(std::int64_t now_utc_ns);
  LinkOptions o_;
  std::unique_ptr<Transport> transport_;
  FrameParser parser_;
  std::optional<Signer> signer_;
  std::optional<SignatureChecker> checker_;
  std::array<std::uint64_t, kDropKinds> drops_{};
  std::uint64_t received_ = 0, sent_ = 0;
  std::uint8_t seq_ = 0;
  std::string chunk_;
  std::mutex send_mutex_;
  std::chrono::steady_clock::time_point next_heartbeat_{};
  bool has_reader_ = false;
};

}  // namespace skyfix::mavlink
