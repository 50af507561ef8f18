#include "skyfix/sensors/io/mavlink_frame.h"

#include <algorithm>
#include <cctype>
#include <cstring>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/link_auth.h"

namespace skyfix::mavlink {
namespace {

constexpr std::size_t kHeaderV2 = 10, kHeaderV1 = 6;

std::uint8_t byte_at(const std::string& s, std::size_t i) { return static_cast<std::uint8_t>(s[i]); }

void put_le(std::string& s, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) s += static_cast<char>((v >> (8 * i)) & 0xFF);
}
std::uint64_t get_le(const std::string& s, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(byte_at(s, at + i)) << (8 * i);
  return v;
}

bool hex_digit(char c) { return std::isxdigit(static_cast<unsigned char>(c)) != 0; }

}  // namespace

std::uint64_t signing_timestamp(std::int64_t utc_ns) {
  const std::int64_t since = utc_ns - kSigningEpochUnixS * 1'000'000'000LL;
  return since <= 0 ? 0 : static_cast<std::uint64_t>(since / 10'000);
}

SigningKey SigningKey::from_passphrase(std::string_view passphrase) {
  SigningKey k;
  const std::string h = sha256(passphrase);
  std::memcpy(k.bytes.data(), h.data(), 32);
  return k;
}

SigningKey SigningKey::read(const std::filesystem::path& file) {
  const std::string text = read_secret_file(file, "MAVLink signing key");
  if (text.empty())
    throw Error(file.string() + ": the MAVLink signing key file is empty (write a passphrase, or 64 hex digits: "
                "head -c 32 /dev/urandom | xxd -p -c 64 > " + file.filename().string() + ")");
  if (text.size() == 64 && std::all_of(text.begin(), text.end(), hex_digit)) {
    SigningKey k;
    for (std::size_t i = 0; i < 32; ++i) k.bytes[i] = static_cast<std::uint8_t>(std::stoi(text.substr(2 * i, 2), nullptr, 16));
    return k;
  }
  return from_passphrase(text);
}

std::uint64_t Signer::next_timestamp(std::int64_t utc_ns) {
  last_ = std::max(last_ + 1, signing_timestamp(utc_ns));
  return last_;
}

std::array<std::uint8_t, 6> signature_of(const SigningKey& key, std::string_view signed_part) {
  std::string data(reinterpret_cast<const char*>(key.bytes.data()), key.bytes.size());
  data.append(signed_part.data(), signed_part.size());
  const std::string h = sha256(data);
  std::array<std::uint8_t, 6> s{};
  std::memcpy(s.data(), h.data(), 6);
  return s;
}

std::string encode_frame(const Message& m, const Header& h, Signer* signer, std::int64_t now_utc_ns) {
  const std::string& full = m.payload();
  std::size_t len = full.size();
  while (len > 1 && full[len - 1] == '\0') --len;  // MAVLink 2 truncates trailing zeros (never below 1 byte)
  std::string w;
  w.reserve(kHeaderV2 + len + 2 + kSignatureBytes + 1);
  w += static_cast<char>(kMagicV2);
  w += static_cast<char>(len);
  w += static_cast<char>(signer ? kIncompatSigned : 0);
  w += '\0';  // compat flags
  w += static_cast<char>(h.seq);
  w += static_cast<char>(h.sysid);
  w += static_cast<char>(h.compid);
  put_le(w, m.id(), 3);
  w.append(full, 0, len);
  std::uint16_t crc = crc16(std::string_view(w).substr(1));
  crc = crc_accumulate(m.def().crc_extra, crc);
  put_le(w, crc, 2);
  if (signer) {
    w += static_cast<char>(signer->link_id());
    put_le(w, signer->next_timestamp(now_utc_ns), 6);
    const auto sig = signature_of(signer->key(), w);
    w.append(reinterpret_cast<const char*>(sig.data()), sig.size());
  }
  return w;
}

const char* to_string(Drop d) {
  switch (d) {
    case Drop::kGarbage: return "garbage bytes";
    case Drop::kBadCrc: return "bad CRC";
    case Drop::kUnknownMessage: return "unknown message id";
    case Drop::kIncompatFlags: return "unknown incompatibility flags";
    case Drop::kTruncated: return "truncated packet";
    case Drop::kUnsigned: return "unsigned packet";
    case Drop::kBadSignature: return "bad signature";
    case Drop::kReplayed: return "replayed packet";
    case Drop::kStale: return "stale timestamp";
  }
  return "?";
}

void FrameParser::drop(Drop d) {
  ++drops_[static_cast<int>(d)];
  recent_.push_back(d);
  if (recent_.size() > 1024) recent_.pop_front();  // a caller that never reads them
}

void FrameParser::feed(std::string_view bytes) {
  if (pos_ > 0 && pos_ >= buf_.size() / 2) {  // compact what was read
    buf_.erase(0, pos_);
    pos_ = 0;
  }
  buf_.append(bytes.data(), bytes.size());
}

void FrameParser::end_of_datagram() {
  if (pos_ < buf_.size()) drop(Drop::kTruncated);  // next() stops only at a marker it cannot complete
  buf_.clear();
  pos_ = 0;
  in_garbage_ = false;
}

std::optional<Frame> FrameParser::next() {
  while (pos_ < buf_.size()) {
    const std::uint8_t magic = byte_at(buf_, pos_);
    if (magic != kMagicV2 && magic != kMagicV1) {
      if (!in_garbage_) drop(Drop::kGarbage);
      in_garbage_ = true;
      ++pos_;
      continue;
    }
    const bool v2 = magic == kMagicV2;
    const std::size_t header = v2 ? kHeaderV2 : kHeaderV1;
    const std::size_t avail = buf_.size() - pos_;
    if (avail < header) return std::nullopt;
    const std::size_t len = byte_at(buf_, pos_ + 1);
    const std::uint8_t incompat = v2 ? byte_at(buf_, pos_ + 2) : 0;
    const bool is_signed = (incompat & kIncompatSigned) != 0;
    const std::size_t total = header + len + 2 + (is_signed ? kSignatureBytes : 0);
    if (avail < total) return std::nullopt;
    Frame f;
    f.version = v2 ? 2 : 1;
    f.incompat = incompat;
    f.compat = v2 ? byte_at(buf_, pos_ + 3) : 0;
    const std::size_t h = v2 ? pos_ + 4 : pos_ + 2;
    f.header.seq = byte_at(buf_, h);
    f.header.sysid = byte_at(buf_, h + 1);
    f.header.compid = byte_at(buf_, h + 2);
    f.msgid = v2 ? static_cast<std::uint32_t>(get_le(buf_, h + 3, 3)) : byte_at(buf_, h + 3);
    const MessageDef* def = find_message(f.msgid);
    const std::uint16_t wire_crc = static_cast<std::uint16_t>(get_le(buf_, pos_ + header + len, 2));
    if (def) {
      std::uint16_t crc = crc16(std::string_view(buf_).substr(pos_ + 1, header - 1 + len));
      crc = crc_accumulate(def->crc_extra, crc);
      if (crc != wire_crc) {  // corrupted, or cut short and followed by another packet: resync
        drop(Drop::kBadCrc);
        in_garbage_ = true;
        ++pos_;
        continue;
      }
    }
    if (!def) {
      // Its CRC cannot be checked, so neither can its length: a real packet of another dialect
      // or a stray marker. Read on from the next byte, as after a bad CRC.
      drop(Drop::kUnknownMessage);
      in_garbage_ = true;
      ++pos_;
      continue;
    }
    in_garbage_ = false;
    if ((incompat & ~kIncompatSigned) != 0) {
      drop(Drop::kIncompatFlags);
      pos_ += total;
      continue;
    }
    f.payload = buf_.substr(pos_ + header, len);
    f.is_signed = is_signed;
    if (is_signed) {
      const std::size_t s = pos_ + header + len + 2;
      f.link_id = byte_at(buf_, s);
      f.timestamp = get_le(buf_, s + 1, 6);
      f.wire = buf_.substr(pos_, total);
    }
    pos_ += total;
    return f;
  }
  return std::nullopt;
}

std::optional<Drop> SignatureChecker::check(const Frame& f, std::int64_t now_utc_ns) {
  const std::string& w = f.wire;
  const auto want = signature_of(key_, std::string_view(w).substr(0, w.size() - 6));
  if (std::memcmp(want.data(), w.data() + w.size() - 6, 6) != 0) return Drop::kBadSignature;
  const auto stream = std::make_tuple(f.header.sysid, f.header.compid, f.link_id);
  const auto it = last_.find(stream);
  if (it != last_.end()) {
    if (f.timestamp <= it->second) return Drop::kReplayed;
  } else {
    const std::uint64_t clock = std::max(newest_, signing_timestamp(now_utc_ns));
    if (f.timestamp + 6'000'000 < clock) return Drop::kStale;  // a minute, in 10 us
  }
  last_[stream] = f.timestamp;
  newest_ = std::max(newest_, f.timestamp);
  return std::nullopt;
}

}  // namespace skyfix::mavlink
