#include "skyfix/sensors/io/link_datagram.h"

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/msg/wire.h"

namespace skyfix {
namespace {
constexpr char kMagic[4] = {'S', 'K', 'Y', 'F'};
constexpr std::uint8_t kSigned = 1;
}  // namespace

std::string encode_link_header(bool sign, LinkKind kind, std::uint32_t seq, const std::string& type, Timestamp t) {
  std::string d(kMagic, 4);
  WireWriter w(d);
  w.put(kLinkVersion);
  w.put(sign ? kSigned : std::uint8_t{0});
  w.put(static_cast<std::uint8_t>(kind));
  w.put(seq);
  w.put_string(type);
  w.put(t);
  return d;
}

bool check_link_prefix(const std::string& d, bool& is_signed, std::string& problem) {
  if (d.size() < kLinkPrefixBytes || d.compare(0, 4, kMagic, 4) != 0) {
    problem = "not a skyfix packet";
    return false;
  }
  const auto version = static_cast<std::uint8_t>(d[4]);
  if (version != kLinkVersion) {
    problem = "link version " + std::to_string(unsigned{version}) + ", this skyfix speaks " +
              std::to_string(unsigned{kLinkVersion});
    return false;
  }
  is_signed = (static_cast<std::uint8_t>(d[5]) & kSigned) != 0;
  return true;
}

LinkBody read_link_body(const std::string& d) {
  if (d.size() < kLinkPrefixBytes) throw Error("datagram shorter than its prefix");
  LinkBody b;
  const auto kind = static_cast<std::uint8_t>(d[6]);
  if (kind > 1) throw Error("unknown datagram kind " + std::to_string(unsigned{kind}));
  b.kind = static_cast<LinkKind>(kind);
  WireReader r(d.data() + kLinkPrefixBytes, d.size() - kLinkPrefixBytes);
  b.seq = r.get<std::uint32_t>();
  if (b.kind == LinkKind::kEnd) return b;
  b.type = r.get_string();
  b.t = r.get<Timestamp>();
  b.payload_offset = d.size() - r.remaining();
  return b;
}

}  // namespace skyfix
