// A compact binary form of messages, for links between graphs (udp_sink → udp_source) and
// for anything else that must carry packets across a process boundary.
//
// A message type opts in with two traits members:
//   static void serialize(const T& m, WireWriter& w);
//   static T deserialize(WireReader& r);
// Numbers are written in the machine's byte order, which is little-endian on every platform
// skyfix targets (x86-64, AArch64); a link between machines of different byte order is not
// supported.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

class WireWriter {
 public:
  explicit WireWriter(std::string& out) : out_(out) {}
  template <class T>
  void put(T v) {
    static_assert(std::is_arithmetic_v<T>);
    const auto* p = reinterpret_cast<const char*>(&v);
    out_.append(p, sizeof v);
  }
  void put_string(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    out_.append(s);
  }
  void put_doubles(const double* v, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) put(v[i]);
  }

 private:
  std::string& out_;
};

class WireReader {
 public:
  WireReader(const char* data, std::size_t size) : p_(data), end_(data + size) {}
  template <class T>
  T get() {
    static_assert(std::is_arithmetic_v<T>);
    need(sizeof(T));
    T v;
    std::memcpy(&v, p_, sizeof v);
    p_ += sizeof v;
    return v;
  }
  std::string get_string() {
    const auto n = get<std::uint32_t>();
    need(n);
    std::string s(p_, n);
    p_ += n;
    return s;
  }
  void get_doubles(double* v, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) v[i] = get<double>();
  }
  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }

 private:
  void need(std::size_t n) const {
    if (static_cast<std::size_t>(end_ - p_) < n) throw Error("truncated message on the wire");
  }
  const char* p_;
  const char* end_;
};

}  // namespace skyfix
