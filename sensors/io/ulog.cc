#include "skyfix/sensors/io/ulog.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>

#include "skyfix/core/base/bytes.h"
#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/core/msg/message.h"

namespace skyfix {
namespace {

std::size_t basic_size(const std::string& t) {
  if (t == "int8_t" || t == "uint8_t" || t == "bool" || t == "char") return 1;
  if (t == "int16_t" || t == "uint16_t") return 2;
  if (t == "int32_t" || t == "uint32_t" || t == "float") return 4;
  if (t == "int64_t" || t == "uint64_t" || t == "double") return 8;
  return 0;
}

double decode(const std::string& t, const std::uint8_t* p) {
  if (t == "float") return load_le<float>(p);
  if (t == "double") return load_le<double>(p);
  if (t == "int8_t") return load_le<std::int8_t>(p);
  if (t == "uint8_t" || t == "bool" || t == "char") return load_le<std::uint8_t>(p);
  if (t == "int16_t") return load_le<std::int16_t>(p);
  if (t == "uint16_t") return load_le<std::uint16_t>(p);
  if (t == "int32_t") return load_le<std::int32_t>(p);
  if (t == "uint32_t") return load_le<std::uint32_t>(p);
  if (t == "int64_t") return static_cast<double>(load_le<std::int64_t>(p));
  if (t == "uint64_t") return static_cast<double>(load_le<std::uint64_t>(p));
  return 0;
}

struct FormatField {
  std::string type, name;
  int count = 1;  // array length (1: scalar)
  bool is_array = false;
};

}  // namespace

std::uint64_t ULog::Topic::timestamp_us(std::size_t i) const {
  const Field& f = field("timestamp");
  if (i >= size()) throw Error("topic '" + name + "' has no sample " + std::to_string(i));
  const std::uint8_t* p = data_.data() + i * sample_size + f.offset;
  // PX4 writes uint64_t; a log may declare another type, and its size is what the sample holds.
  if (f.type == "uint64_t" || f.type == "int64_t") return load_le<std::uint64_t>(p);
  const double v = decode(f.type, p);
  return std::isfinite(v) && v > 0 ? (v < 1.8e19 ? static_cast<std::uint64_t>(v) : UINT64_MAX) : 0;
}

const ULog::Field& ULog::Topic::field(const std::string& path) const {
  auto it = index_.find(path);
  if (it == index_.end()) {
    std::vector<std::string> names;
    for (const auto& f : fields) names.push_back(f.path);
    throw Error("topic '" + name + "' has no field '" + path + "'" + did_you_mean(path, names));
  }
  return fields[it->second];
}

bool ULog::Topic::has(const std::string& f) const { return index_.count(f) > 0; }

double ULog::Topic::value(std::size_t i, const std::string& path) const {
  const Field& f = field(path);
  return decode(f.type, data_.data() + i * sample_size + f.offset);
}

const ULog::Topic* ULog::topic(const std::string& name, int multi_id) const {
  auto it = topics_.find({name, multi_id});
  return it == topics_.end() ? nullptr : &it->second;
}

std::vector<const ULog::Topic*> ULog::topics() const {
  std::vector<const Topic*> out;
  for (const auto& [_, t] : topics_) out.push_back(&t);
  return out;
}

ULog ULog::read(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error("cannot open ULog file '" + file.string() + "'");
  const std::vector<std::uint8_t> buf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse(buf, file.string());
}

ULog ULog::parse(const std::vector<std::uint8_t>& buf, const std::string& name) {
  auto fail = [&](std::size_t at, const std::string& what) -> Error {
    return Error(name + ": offset " + std::to_string(at) + ": " + what);
  };
  static const std::uint8_t kMagic[7] = {'U', 'L', 'o', 'g', 0x01, 0x12, 0x35};
  if (buf.size() < 16 || std::memcmp(buf.data(), kMagic, 7) != 0) throw fail(0, "not a ULog file (bad magic)");
  ULog log;
  log.start_us_ = load_le<std::uint64_t>(buf.data() + 8);

  std::map<std::string, std::vector<FormatField>> formats;
  struct Sub {
    std::string topic;
    int multi_id;
  };
  std::map<std::uint16_t, Sub> subs;

  auto parse_format = [&](const std::string& text, std::size_t at) {
    const auto colon = text.find(':');
    if (colon == std::string::npos) throw fail(at, "format without ':'");
    std::vector<FormatField> fields;
    for (const auto& part : split(text.substr(colon + 1), ';')) {
      const std::string p = trim(part);
      if (p.empty()) continue;
      const auto sp = p.find(' ');
      if (sp == std::string::npos) throw fail(at, "bad format field '" + p + "'");
      FormatField f;
      f.type = p.substr(0, sp);
      f.name = p.substr(sp + 1);
      const auto br = f.type.find('[');
      if (br != std::string::npos) {
        // A message is at most 65535 bytes: so is an array's count.
        const std::string n = f.type.substr(br + 1, f.type.find(']', br) - br - 1);
        char* end = nullptr;
        const long count = std::strtol(n.c_str(), &end, 10);
        if (n.empty() || *end != '\0' || count < 0 || count > 65535)
          throw fail(at, "bad array size in format field '" + p + "'");
        f.count = static_cast<int>(count);
        f.is_array = true;
        f.type = f.type.substr(0, br);
      }
      fields.push_back(f);
    }
    formats[text.substr(0, colon)] = fields;
  };

  // Flattens a format into fields with offsets; returns its size in bytes.
  long at_most_fields = 0;  // reset per subscription below
  std::function<std::size_t(const std::string&, const std::string&, std::size_t, std::vector<Field>&, int)> flatten =
      [&](const std::string& fmt, const std::string& prefix, std::size_t offset, std::vector<Field>& out,
          int depth) -> std::size_t {
    if (depth > 16) throw Error(name + ": format nesting too deep");
    // A message holds at most 65535 bytes; nested arrays of empty types must not loop for ever.
    if (at_most_fields-- <= 0 || offset > 65535) throw Error(name + ": format larger than a ULog message");
    auto it = formats.find(fmt);
    if (it == formats.end()) throw Error(name + ": unknown format '" + fmt + "'");
    std::size_t at = offset;
    for (const auto& f : it->second) {
      const std::size_t bs = basic_size(f.type);
      for (int k = 0; k < f.count; ++k) {
        const std::string path = prefix + f.name + (f.is_array ? "[" + std::to_string(k) + "]" : "");
        if (bs) {
          if (f.name.rfind("_padding", 0) != 0) out.push_back({path, f.type, at});
          at += bs;
        } else {
          at += flatten(f.type, path + ".", at, out, depth + 1);
        }
      }
    }
    return at - offset;
  };

  std::size_t pos = 16;
  while (pos + 3 <= buf.size()) {
    const std::uint16_t size = load_le<std::uint16_t>(buf.data() + pos);
    const char type = static_cast<char>(buf[pos + 2]);
    const std::size_t body = pos + 3;
    if (body + size > buf.size()) break;  // a log cut short: keep what was complete
    const std::uint8_t* b = buf.data() + body;
    switch (type) {
      case 'F':
        parse_format(std::string(reinterpret_cast<const char*>(b), size), pos);
        break;
      case 'I': {
        if (size < 1 || 1u + b[0] > size) throw fail(pos, "info message shorter than its key");
        const std::uint8_t klen = b[0];
        const std::string key(reinterpret_cast<const char*>(b + 1), klen);
        const auto sp = key.find(' ');
        const std::string ktype = key.substr(0, sp), kname = key.substr(sp + 1);
        const std::uint8_t* v = b + 1 + klen;
        const std::size_t vlen = size - 1 - klen;
        if (ktype.rfind("char[", 0) == 0) log.info_[kname] = std::string(reinterpret_cast<const char*>(v), vlen);
        else if (basic_size(ktype) == vlen) log.info_[kname] = format_number(decode(ktype, v));
        break;
      }
      case 'A': {
        if (size < 3) throw fail(pos, "subscription message too short");
        const int multi = b[0];
        const std::uint16_t id = load_le<std::uint16_t>(b + 1);
        const std::string topic(reinterpret_cast<const char*>(b + 3), size - 3);
        subs[id] = {topic, multi};
        Topic& t = log.topics_[{topic, multi}];
        if (t.fields.empty()) {
          t.name = topic;
          t.multi_id = multi;
          at_most_fields = 1 << 20;
          t.sample_size = flatten(topic, "", 0, t.fields, 0);
          for (std::size_t i = 0; i < t.fields.size(); ++i) t.index_[t.fields[i].path] = i;
        }
        break;
      }
      case 'D': {
        if (size < 2) throw fail(pos, "data message too short");
        const std::uint16_t id = load_le<std::uint16_t>(b);
        auto it = subs.find(id);
        if (it == subs.end()) break;  // data before its subscription: skip
        Topic& t = log.topics_[{it->second.topic, it->second.multi_id}];
        // The trailing padding of a message may be left out of the data: pad it back.
        std::vector<std::uint8_t> sample(b + 2, b + size);
        sample.resize(t.sample_size, 0);
        t.data_.insert(t.data_.end(), sample.begin(), sample.end());
        break;
      }
      case 'L':
        if (size > 9) log.messages_.emplace_back(reinterpret_cast<const char*>(b + 9), size - 9);
        break;
      case 'C':
        if (size > 11) log.messages_.emplace_back(reinterpret_cast<const char*>(b + 11), size - 11);
        break;
      default:  // B (flags), M (multi info), P/Q (parameters), R, S (sync), O (dropout)
        break;
    }
    pos = body + size;
  }
  if (pos < buf.size()) log.truncated_at_ = pos;
  return log;
}

}  // namespace skyfix
