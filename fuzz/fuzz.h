// Shared by the fuzz targets: each defines LLVMFuzzerTestOneInput, which libFuzzer calls
// (`make fuzz`, clang) and which fuzz_replay.cc calls on the seed corpus and the regression
// inputs in the normal build (`make test`, any compiler). A target returns 0 for any input
// that the code under test rejects cleanly (skyfix::Error); a crash, a sanitizer report, an
// uncaught exception of another type or a failed FUZZ_CHECK is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#define FUZZ_CHECK(cond, what)                                           \
  do {                                                                   \
    if (!(cond)) {                                                       \
      std::fprintf(stderr, "fuzz check failed: %s (%s)\n", #cond, what); \
      std::abort();                                                      \
    }                                                                    \
  } while (0)

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace skyfix::fuzz {
inline std::string text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}
}  // namespace skyfix::fuzz
