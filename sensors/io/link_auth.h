// Authenticated datagrams for links between vehicles: a shared key, an HMAC-SHA256 over every
// datagram, a sequence number per sender stream and a time window, as MAVLink 2's message
// signing does (there: a 48-bit truncated SHA-256 over key, header, payload, link id and
// timestamp; here the full 32-byte HMAC, RFC 2104, through OpenSSL's libcrypto).
//
//   LinkKey key = LinkKey::read("/etc/skyfix/swarm.key");      // >= 16 bytes
//   LinkSigner signer(key);                                      // one per sending stream
//   std::string d = ...;  signer.sign(d, now_ns);                // appends the trailer
//   LinkVerifier verifier(key, 5.0);                             // receiving side
//   if (verifier.verify(d, now_ns) == LinkCheck::kOk) ...        // d without its trailer
//
// Trailer (appended to the datagram, covered by the HMAC except the HMAC itself):
//   stream id (u64, random per signer: a sender restart is a new stream), sequence (u32,
//   from 0), send time (i64 ns, the sender's clock), HMAC-SHA256 (32 bytes).
// A datagram is dropped, and counted by its reason, when its HMAC does not verify (another
// key, or altered: `forged`), its sequence was seen before on its stream (`replayed`), its
// send time is further than the window from the receiver's clock (`stale`: an old datagram
// replayed, or clocks apart), or it is too short to hold a trailer (`malformed`).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>

namespace skyfix {

class LinkKey {
 public:
  // The file's bytes, a trailing newline removed. Throws Error when it cannot be read or holds
  // fewer than 16 bytes; warns when others may read it.
  static LinkKey read(const std::filesystem::path& file);
  explicit LinkKey(std::string bytes) : bytes_(std::move(bytes)) {}
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

// The bytes of a key file, a trailing newline removed. Throws Error naming the file when it
// cannot be read; warns when others may read it. `what` names the secret in messages.
std::string read_secret_file(const std::filesystem::path& file, const char* what);

// HMAC-SHA256 of `data` under `key` (32 bytes).
std::string hmac_sha256(const std::string& key, const std::string& data);
// SHA-256 of `data` (32 bytes).
std::string sha256(std::string_view data);
// SHA-256 of `data` as 64 lowercase hex digits, as sha256sum prints it (skyfix-deploy's
// --expect-sha256 pins a config with it).
std::string sha256_hex(const std::string& data);

constexpr std::size_t kLinkTrailerBytes = 8 + 4 + 8 + 32;

class LinkSigner {
 public:
  explicit LinkSigner(LinkKey key);  // a random stream id
  LinkSigner(LinkKey key, std::uint64_t stream_id) : key_(std::move(key)), stream_(stream_id) {}
  // Appends the trailer for the next sequence number.
  void sign(std::string& datagram, std::int64_t now_ns);
  std::uint64_t stream_id() const { return stream_; }
  std::uint32_t next_sequence() const { return seq_; }

 private:
  LinkKey key_;
  std::uint64_t stream_ = 0;
  std::uint32_t seq_ = 0;
};

enum class LinkCheck { kOk, kForged, kReplayed, kStale, kMalformed };
const char* to_string(LinkCheck c);

class LinkVerifier {
 public:
  LinkVerifier(LinkKey key, double window_s)
      : key_(std::move(key)), window_ns_(static_cast<std::int64_t>(window_s * 1e9)) {}
  // Checks and, when ok, strips the trailer from `datagram`. Only an ok datagram advances its
  // stream's sequence, so a forged one cannot block the genuine ones.
  LinkCheck verify(std::string& datagram, std::int64_t now_ns);
  // The sequence gap of the last ok datagram on its stream (0: none lost before it).
  std::uint64_t last_gap() const { return gap_; }

 private:
  LinkKey key_;
  std::int64_t window_ns_;
  std::map<std::uint64_t, std::uint32_t> next_;  // per stream: the next unseen sequence
  std::uint64_t gap_ = 0;
};

}  // namespace skyfix
