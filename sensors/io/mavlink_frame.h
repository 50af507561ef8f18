// MAVLink framing and signing: bytes to packets and back (https://mavlink.io/en/guide/serialization.html
// and .../message_signing.html).
//
//   FrameParser parser;                                  // one per link
//   parser.feed(bytes);                                  // any chunking: a stream or datagrams
//   while (auto f = parser.next()) use(*f);              // good packets; the rest counted by reason
//   std::string wire = encode_frame(msg, header, &signer);
//
// MAVLink 2 (0xFD): 10-byte header (len, incompat and compat flags, seq, sysid, compid, 24-bit
// message id), the payload with its trailing zeros removed, CRC-16/MCRF4XX over header and
// payload and the message's CRC_EXTRA, and when incompat flag 0x01 is set a 13-byte signature
// (link id, 48-bit timestamp in 10 us since 2015-01-01 UTC, the first 6 bytes of SHA-256 over the
// 32-byte key, the packet and the link id and timestamp). MAVLink 1 (0xFE, 6-byte header, 8-bit
// id) is read, never written. A packet with an incompatibility flag skyfix does not know is
// discarded (the rule of the spec); unknown compat flags are ignored.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>

#include "skyfix/sensors/io/mavlink_messages.h"

namespace skyfix::mavlink {

constexpr std::uint8_t kMagicV2 = 0xFD, kMagicV1 = 0xFE;
constexpr std::uint8_t kIncompatSigned = 0x01;
constexpr std::size_t kSignatureBytes = 13;
// The signing clock: 10 us units since 2015-01-01T00:00:00Z.
constexpr std::int64_t kSigningEpochUnixS = 1420070400;
std::uint64_t signing_timestamp(std::int64_t utc_ns);

// The secret of a signed link: 32 bytes.
struct SigningKey {
  std::array<std::uint8_t, 32> bytes{};
  // A key file holds 64 hex digits (the key itself), or else a passphrase whose SHA-256 is the
  // key (what Mission Planner, MAVProxy's `signing setup` and node-mavlink's
  // MavLinkPacketSignature.key do). A trailing newline is ignored. Throws Error naming the
  // file when it cannot be read or is empty; warns when others may read it.
  static SigningKey read(const std::filesystem::path& file);
  static SigningKey from_passphrase(std::string_view passphrase);
};

struct Header {
  std::uint8_t seq = 0, sysid = 1, compid = 1;
};

class Signer {
 public:
  Signer(SigningKey key, std::uint8_t link_id) : key_(key), link_id_(link_id) {}
  // The next timestamp: the clock, and always past the previous one (the spec's rule for senders).
  std::uint64_t next_timestamp(std::int64_t utc_ns);
  const SigningKey& key() const { return key_; }
  std::uint8_t link_id() const { return link_id_; }

 private:
  SigningKey key_;
  std::uint8_t link_id_;
  std::uint64_t last_ = 0;
};

// A MAVLink 2 packet of `m`, signed when `signer` is given (now_utc_ns: the signing clock).
std::string encode_frame(const Message& m, const Header& h, Signer* signer = nullptr, std::int64_t now_utc_ns = 0);

// The 6 signature bytes of a packet whose bytes (from the magic to the timestamp) are `signed_part`.
std::array<std::uint8_t, 6> signature_of(const SigningKey& key, std::string_view signed_part);

struct Frame {
  int version = 2;
  Header header;
  std::uint32_t msgid = 0;
  std::uint8_t incompat = 0, compat = 0;
  std::string payload;  // as on the wire (a MAVLink 2 payload may be truncated)
  bool is_signed = false;
  std::uint8_t link_id = 0;
  std::uint64_t timestamp = 0;  // signing timestamp
  std::string wire;             // signed packets: the whole packet (what the signature covers)
};

// Why a packet, or bytes, were not delivered.
enum class Drop {
  kGarbage,          // bytes before a start marker (counted per run of bytes)
  kBadCrc,           // checksum wrong: a corrupted or cut packet (the parser resyncs after its marker)
  kUnknownMessage,   // an id skyfix has no definition (CRC_EXTRA) for: cannot be checked, skipped
  kIncompatFlags,    // an incompatibility flag skyfix does not implement
  kTruncated,        // a datagram ended inside a packet
  kUnsigned,         // unsigned on a link that requires signing
  kBadSignature,     // signature does not match the key (another key, or forged)
  kReplayed,         // timestamp not after the last one of its stream (sysid, compid, link id)
  kStale,            // a new stream whose timestamp is over a minute behind the link's clock
};
constexpr int kDropKinds = 9;
const char* to_string(Drop d);

class FrameParser {
 public:
  void feed(std::string_view bytes);
  // The next packet whose framing and CRC check, or nullopt when more bytes are needed.
  std::optional<Frame> next();
  // Datagram transports: what is left is a truncated packet (counted), not the start of the next.
  void end_of_datagram();
  const std::array<std::uint64_t, kDropKinds>& drops() const { return drops_; }
  // The reason of each drop since the last call, oldest first (for the bad-input log).
  std::deque<Drop>& recent() { return recent_; }

 private:
  void drop(Drop d);
  std::string buf_;
  std::size_t pos_ = 0;
  bool in_garbage_ = false;
  std::array<std::uint64_t, kDropKinds> drops_{};
  std::deque<Drop> recent_;
};

// The receiving side of MAVLink's signing rules. Per stream (sysid, compid, link id) a
// timestamp must exceed the stream's last; a stream not seen before must be no more than a
// minute behind the link's clock, which is the larger of the system clock and the newest
// timestamp accepted. Only signed packets that verify change the state.
class SignatureChecker {
 public:
  explicit SignatureChecker(SigningKey key) : key_(key) {}
  // nullopt: accepted; else the reason (kBadSignature, kReplayed, kStale).
  std::optional<Drop> check(const Frame& f, std::int64_t now_utc_ns);

 private:
  SigningKey key_;
  std::map<std::tuple<std::uint8_t, std::uint8_t, std::uint8_t>, std::uint64_t> last_;
  std::uint64_t newest_ = 0;
};

}  // namespace skyfix::mavlink
