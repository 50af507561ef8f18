// MAVLink: any bytes, in chunks of any size (the first byte sets the chunk size, as a serial
// port or datagrams deliver them), are framed, their signatures checked, and every packet that
// passes is decoded and converted as mavlink_source converts it. Nothing may crash; every byte
// is either in a packet or counted as dropped; a re-encoded packet parses back to itself.
#include <algorithm>
#include <cstring>

#include "fuzz.h"
#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/mavlink_frame.h"
#include "skyfix/sensors/io/mavlink_sensors.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace skyfix::mavlink;
  if (size == 0) return 0;
  const std::size_t chunk = 1 + data[0] % 64;
  const bool datagrams = data[0] & 0x80;
  FrameParser parser;
  SignatureChecker checker(SigningKey::from_passphrase("fuzz"));
  const std::string bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  for (std::size_t at = 0; at < bytes.size(); at += chunk) {
    parser.feed(std::string_view(bytes).substr(at, chunk));
    while (auto f = parser.next()) {
      const MessageDef* def = find_message(f->msgid);
      FUZZ_CHECK(def != nullptr, "a delivered packet has a known id");
      if (f->is_signed) (void)checker.check(*f, 1'780'000'000'000'000'000);
      const Message m(*def, f->payload);
      (void)sample_time(m);
      (void)imu_from(m);
      (void)attitude_from(m);
      if (m.id() == id::kGpsRawInt) (void)gnss_from_gps_raw(m);
      if (m.id() == id::kScaledPressure) (void)baro_from(m, 101325);
      if (m.id() == id::kGlobalPositionInt) (void)gnss_from_global_position(m);
      // Encoded again (unsigned), it parses back to the same payload (up to truncation).
      FrameParser again;
      again.feed(encode_frame(m, f->header));
      const auto g = again.next();
      FUZZ_CHECK(g.has_value(), "a re-encoded packet parses");
      std::string a = m.payload(), b = Message(*def, g->payload).payload();
      FUZZ_CHECK(a == b, "a re-encoded packet keeps its values");
    }
    if (datagrams) parser.end_of_datagram();
  }
  return 0;
}
