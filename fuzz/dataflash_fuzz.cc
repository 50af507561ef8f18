// ArduPilot DataFlash: any bytes are read (what is complete is kept) or refused with an Error;
// every field of the first records of every type is read.
#include "fuzz.h"
#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/dataflash.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace skyfix;
  try {
    const DataFlash log = DataFlash::parse(std::vector<std::uint8_t>(data, data + size), "fuzz.bin");
    for (const std::string& name : log.type_names()) {
      const DataFlash::Type* t = log.type(name);
      if (!t) continue;
      const std::size_t n = std::min<std::size_t>(t->size(), 16);
      for (std::size_t i = 0; i < n; ++i)
        for (const auto& f : t->fields) {
          if (f.format == 'n' || f.format == 'N' || f.format == 'Z') (void)t->text(i, f.name);
          else if (f.format != 'a') (void)t->value(i, f.name);
        }
    }
    (void)log.utc_offset_ns();
  } catch (const Error&) {
  }
  return 0;
}
