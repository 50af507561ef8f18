// udp_source's datagrams: any bytes are a packet of a known message type, an end of stream,
// or refused (malformed, forged, wrong type); the same path as the node (link_datagram.h,
// the verifier of link_auth.h, the message type's wire form), with and without a key.
#include "fuzz.h"
#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/msg/message.h"
#include "skyfix/sensors/io/link_auth.h"
#include "skyfix/sensors/io/link_datagram.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace skyfix;
  static const LinkKey key(std::string(32, 'k'));
  for (const bool keyed : {false, true}) {
    std::string d = fuzz::text(data, size);
    bool is_signed = false;
    std::string problem;
    if (!check_link_prefix(d, is_signed, problem)) continue;
    if (keyed) {
      LinkVerifier verifier(key, 1e9);
      if (verifier.verify(d, 0) != LinkCheck::kOk) continue;
    } else if (is_signed) {
      if (d.size() < 7 + kLinkTrailerBytes) continue;
      d.resize(d.size() - kLinkTrailerBytes);
    }
    try {
      const LinkBody b = read_link_body(d);
      FUZZ_CHECK(b.payload_offset <= d.size(), "payload past the end");
      if (b.kind == LinkKind::kEnd) continue;
      if (const MessageType* t = find_message_type(b.type); t && t->deserialize)
        (void)t->deserialize(d.data() + b.payload_offset, d.size() - b.payload_offset);
    } catch (const Error&) {
    }
  }
  return 0;
}
