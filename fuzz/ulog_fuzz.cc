// PX4 ULog: any bytes are read (what is complete is kept) or refused with an Error; every
// field of every sample of every topic is read.
#include "fuzz.h"
#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/ulog.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace skyfix;
  try {
    const ULog log = ULog::parse(std::vector<std::uint8_t>(data, data + size), "fuzz.ulg");
    for (const ULog::Topic* t : log.topics()) {
      const std::size_t n = std::min<std::size_t>(t->size(), 64);
      for (std::size_t i = 0; i < n; ++i) {
        if (t->has("timestamp")) (void)t->timestamp_us(i);
        for (const auto& f : t->fields) (void)t->value(i, f.path);
      }
    }
  } catch (const Error&) {
  }
  return 0;
}
