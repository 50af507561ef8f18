// The datagram layout of the link between graphs (udp_sink -> udp_source):
//
//   "SKYF", version (u8, kLinkVersion), flags (u8; bit 0: signed), kind (u8: 0 data, 1 end of
//   stream), sequence (u32), type name (string), timestamp (i64 ns), payload (the message
//   type's wire form), and when signed the trailer of sensors/io/link_auth.h.
//
//   std::string d = encode_link_header(signed, LinkKind::kData, seq, "PoseEstimate", t);
//   type->serialize(value, d);
//   ...
//   if (check_link_prefix(d, problem) ...) { /* verify or strip the trailer */ }
//   LinkBody b = read_link_body(d);                 // throws Error when the body is cut short
//   type->deserialize(d.data() + b.payload_offset, d.size() - b.payload_offset);
#pragma once

#include <cstdint>
#include <string>

#include "skyfix/core/base/time.h"

namespace skyfix {

// 2: signed datagrams; 3: PoseEstimate carries pitch and roll; 4: Track3D carries status,
// velocity and reprojection error.
constexpr std::uint8_t kLinkVersion = 4;
enum class LinkKind : std::uint8_t { kData = 0, kEnd = 1 };
// The fixed prefix: magic (4), version, flags, kind.
constexpr std::size_t kLinkPrefixBytes = 7;

std::string encode_link_header(bool sign, LinkKind kind, std::uint32_t seq, const std::string& type, Timestamp t);

// The fixed prefix (magic, version): false with `problem` when the datagram is not one of
// this link's. `is_signed` says whether a signature trailer follows the payload.
bool check_link_prefix(const std::string& datagram, bool& is_signed, std::string& problem);

struct LinkBody {
  LinkKind kind = LinkKind::kData;
  std::uint32_t seq = 0;
  std::string type;
  Timestamp t = 0;
  std::size_t payload_offset = 0;  // where the message's wire form starts
};
// The body of a datagram whose prefix passed and whose trailer is gone. Throws Error when it
// is cut short or its kind is unknown.
LinkBody read_link_body(const std::string& datagram);

}  // namespace skyfix
