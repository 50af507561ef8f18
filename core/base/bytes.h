// Little-endian values in byte buffers: the binary logs and links skyfix reads (ULog, DataFlash,
// MAVLink) are little-endian, as is every host skyfix builds on.
#pragma once

#include <cstring>

namespace skyfix {

template <class T>
T load_le(const void* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

template <class T>
void store_le(void* p, T v) {
  std::memcpy(p, &v, sizeof v);
}

}  // namespace skyfix
