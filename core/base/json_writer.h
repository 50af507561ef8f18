// JsonWriter: builds one JSON text in order, with the commas placed for you.
//
//   JsonWriter j;
//   j.begin_object().key("lat").value(52.1).key("tags").begin_array().value("a").end_array().end_object();
//   j.str();  // {"lat":52.1,"tags":["a"]}
//
// Non-finite numbers are written as null (JSON has no NaN). Recordings (MCAP, the Foxglove
// server) and reports use it.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace skyfix {

class JsonWriter {
 public:
  JsonWriter& begin_object() { return open('{'); }
  JsonWriter& end_object() { return close('}'); }
  JsonWriter& begin_array() { return open('['); }
  JsonWriter& end_array() { return close(']'); }
  JsonWriter& key(std::string_view k);
  JsonWriter& value(double v);
  JsonWriter& value(std::int64_t v);
  JsonWriter& value(int v) { return value(static_cast<std::int64_t>(v)); }
  JsonWriter& value(bool v);
  JsonWriter& value(std::string_view v);
  JsonWriter& value(const char* v) { return value(std::string_view(v)); }
  JsonWriter& null();
  // A value that is already JSON text.
  JsonWriter& raw(std::string_view json);
  // key(k).value(v) in one call.
  template <class V>
  JsonWriter& field(std::string_view k, const V& v) {
    return key(k).value(v);
  }
  const std::string& str() const { return s_; }
  std::string take() { return std::move(s_); }

 private:
  JsonWriter& open(char c);
  JsonWriter& close(char c);
  void separate();
  std::string s_;
  std::vector<char> first_;  // per open container: nothing written in it yet
  bool after_key_ = false;
};

// RFC 4648 base64 (with padding): how JSON carries bytes (Foxglove's CompressedImage.data).
std::string base64_encode(std::string_view bytes);

}  // namespace skyfix
