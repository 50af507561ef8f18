// Generic messages: a scalar and a vector of reals. Sources of test signals, probes and
// simple sensors (a rangefinder, a temperature) use them.
#pragma once

#include <string>
#include <vector>

#include "skyfix/core/msg/csv_cells.h"
#include "skyfix/core/msg/message.h"

namespace skyfix::msg {

struct Scalar {
  double value = 0;
};

struct Vector {
  std::vector<double> values;
};

}  // namespace skyfix::msg

namespace skyfix {

template <>
struct MessageTraits<msg::Scalar> {
  static constexpr const char* kName = "Scalar";
  static constexpr const char* kDoc = "one real number";
  static msg::Scalar interpolate(const msg::Scalar& a, const msg::Scalar& b, double alpha) {
    return {a.value + alpha * (b.value - a.value)};
  }
  static void csv_header(std::vector<std::string>& c) { c.push_back("value"); }
  static void csv_row(const msg::Scalar& m, std::vector<std::string>& c) { push_cells(c, {m.value}); }
  static void serialize(const msg::Scalar& m, WireWriter& w) { w.put(m.value); }
  static msg::Scalar deserialize(WireReader& r) { return {r.get<double>()}; }
};

template <>
struct MessageTraits<msg::Vector> {
  static constexpr const char* kName = "Vector";
  static constexpr const char* kDoc = "a list of real numbers (element-wise interpolation needs equal lengths)";
  static msg::Vector interpolate(const msg::Vector& a, const msg::Vector& b, double alpha) {
    if (a.values.size() != b.values.size()) return alpha < 0.5 ? a : b;
    msg::Vector out;
    out.values.resize(a.values.size());
    for (std::size_t i = 0; i < a.values.size(); ++i) out.values[i] = a.values[i] + alpha * (b.values[i] - a.values[i]);
    return out;
  }
  // The header cannot know the length; columns are named v0..vN by csv_sink from the first row.
  static void csv_header(std::vector<std::string>&) {}
  static void csv_row(const msg::Vector& m, std::vector<std::string>& c) {
    for (double v : m.values) c.push_back(format_number(v));
  }
  static void serialize(const msg::Vector& m, WireWriter& w) {
    w.put<std::uint32_t>(static_cast<std::uint32_t>(m.values.size()));
    w.put_doubles(m.values.data(), m.values.size());
  }
  static msg::Vector deserialize(WireReader& r) {
    msg::Vector m;
    m.values.resize(r.get<std::uint32_t>());
    r.get_doubles(m.values.data(), m.values.size());
    return m;
  }
};

}  // namespace skyfix
