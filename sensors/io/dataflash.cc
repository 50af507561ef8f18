#include "skyfix/sensors/io/dataflash.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>

#include "skyfix/core/base/bytes.h"
#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/time.h"

namespace skyfix {
namespace {

constexpr std::uint8_t kHead1 = 0xA3, kHead2 = 0x95, kFmt = 128;

// Bytes of one field of format character c; 0 for a character the format does not know.
std::size_t field_size(char c) {
  switch (c) {
    case 'b': case 'B': case 'M': return 1;
    case 'h': case 'H': case 'c': case 'C': return 2;
    case 'i': case 'I': case 'f': case 'e': case 'E': case 'L': case 'n': return 4;
    case 'd': case 'q': case 'Q': return 8;
    case 'N': return 16;
    case 'Z': case 'a': return 64;
  }
  return 0;
}

std::string fixed_text(const std::uint8_t* p, std::size_t n) {
  const char* c = reinterpret_cast<const char*>(p);
  return std::string(c, strnlen(c, n));
}

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t comma = s.find(',', start);
    out.push_back(s.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

struct RawType {
  DataFlash::Type type;
  std::vector<std::uint8_t> data;  // records, `length` bytes each
  std::string unit_ids, mult_ids;  // FMTU, one character per field
};

}  // namespace

std::uint64_t DataFlash::Type::time_us(std::size_t i) const {
  if (has("TimeUS")) return static_cast<std::uint64_t>(value(i, "TimeUS"));
  if (has("TimeMS")) return static_cast<std::uint64_t>(value(i, "TimeMS")) * 1000;
  throw Error("DataFlash " + name + " has neither TimeUS nor TimeMS");
}

const DataFlash::Field& DataFlash::Type::field(const std::string& n) const {
  for (const Field& f : fields)
    if (f.name == n) return f;
  std::string names;
  for (const Field& f : fields) names += (names.empty() ? "" : ", ") + f.name;
  throw Error("DataFlash " + name + " has no field '" + n + "' (it has " + names + ")");
}

bool DataFlash::Type::has(const std::string& n) const {
  for (const Field& f : fields)
    if (f.name == n) return true;
  return false;
}

double DataFlash::Type::value(std::size_t i, const std::string& n) const {
  const Field& f = field(n);
  const std::uint8_t* p = data_.data() + i * length + f.offset;
  switch (f.format) {
    case 'b': return load_le<std::int8_t>(p);
    case 'B': case 'M': return load_le<std::uint8_t>(p);
    case 'h': return load_le<std::int16_t>(p);
    case 'H': return load_le<std::uint16_t>(p);
    case 'i': return load_le<std::int32_t>(p);
    case 'I': return load_le<std::uint32_t>(p);
    case 'f': return load_le<float>(p);
    case 'd': return load_le<double>(p);
    case 'q': return static_cast<double>(load_le<std::int64_t>(p));
    case 'Q': return static_cast<double>(load_le<std::uint64_t>(p));
    case 'c': return load_le<std::int16_t>(p) * 0.01;
    case 'C': return load_le<std::uint16_t>(p) * 0.01;
    case 'e': return load_le<std::int32_t>(p) * 0.01;
    case 'E': return load_le<std::uint32_t>(p) * 0.01;
    case 'L': return load_le<std::int32_t>(p) * 1e-7;
  }
  throw Error("DataFlash " + name + "." + n + " is not a number (format '" + std::string(1, f.format) + "')");
}

std::string DataFlash::Type::text(std::size_t i, const std::string& n) const {
  const Field& f = field(n);
  return fixed_text(data_.data() + i * length + f.offset, field_size(f.format));
}

DataFlash DataFlash::read(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot read the DataFlash log");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse(bytes, file.string());
}

DataFlash DataFlash::parse(const std::vector<std::uint8_t>& b, const std::string& name) {
  DataFlash log;
  std::map<std::uint8_t, RawType> raw;
  std::map<char, std::string> units;
  std::map<char, double> mults;
  // FMT's own layout, as every log starts by describing it.
  RawType fmt;
  fmt.type.name = "FMT";
  fmt.type.id = kFmt;
  fmt.type.length = 86;
  raw[kFmt] = fmt;
  std::size_t i = 0;
  bool first = true;
  while (i + 3 <= b.size()) {
    if (b[i] != kHead1 || b[i + 1] != kHead2) {
      if (first) throw Error(name + ": offset 0: not a DataFlash log (it does not start with 0xA3 0x95)");
      ++log.skipped_;
      ++i;
      continue;
    }
    first = false;
    const std::uint8_t id = b[i + 2];
    auto it = raw.find(id);
    if (it == raw.end()) {  // a record of a type not (yet) described: resync at the next header
      ++log.skipped_;
      ++i;
      continue;
    }
    RawType& t = it->second;
    if (i + 3 + t.type.length > b.size()) {
      log.truncated_at_ = i;
      break;
    }
    const std::uint8_t* p = b.data() + i + 3;
    if (id == kFmt) {
      const std::uint8_t type = p[0], length = p[1];
      RawType d;
      d.type.id = type;
      d.type.name = fixed_text(p + 2, 4);
      const std::string format = fixed_text(p + 6, 16);
      const std::vector<std::string> columns = split_commas(fixed_text(p + 22, 64));
      if (length < 3 || columns.size() != format.size())
        throw Error(name + ": offset " + std::to_string(i) + ": FMT of " + d.type.name + " has " +
                    std::to_string(format.size()) + " formats for " + std::to_string(columns.size()) + " columns");
      std::size_t off = 0;
      for (std::size_t k = 0; k < format.size(); ++k) {
        const std::size_t n = field_size(format[k]);
        if (n == 0)
          throw Error(name + ": offset " + std::to_string(i) + ": FMT of " + d.type.name + ": unknown format '" +
                      std::string(1, format[k]) + "'");
        d.type.fields.push_back({columns[k], format[k], off, "", 0});
        off += n;
      }
      d.type.length = length - 3u;
      if (off != d.type.length)
        throw Error(name + ": offset " + std::to_string(i) + ": FMT of " + d.type.name + " says " +
                    std::to_string(length) + " bytes, its fields take " + std::to_string(off + 3));
      if (type != kFmt) raw[type] = std::move(d);
    } else {
      t.data.insert(t.data.end(), p, p + t.type.length);
    }
    i += 3 + t.type.length;
  }
  // Units and multipliers, and the instance column, from FMTU, UNIT and MULT.
  auto records = [&](const char* n) -> RawType* {
    for (auto& [id, t] : raw)
      if (t.type.name == n) return &t;
    return nullptr;
  };
  auto view = [](RawType& r) {
    Type t = r.type;
    t.data_ = r.data;
    return t;
  };
  if (RawType* u = records("UNIT")) {
    const Type t = view(*u);
    for (std::size_t k = 0; k < t.size(); ++k) units[static_cast<char>(t.value(k, "Id"))] = t.text(k, "Label");
  }
  if (RawType* m = records("MULT")) {
    const Type t = view(*m);
    for (std::size_t k = 0; k < t.size(); ++k) mults[static_cast<char>(t.value(k, "Id"))] = t.value(k, "Mult");
  }
  if (RawType* f = records("FMTU")) {
    const Type t = view(*f);
    for (std::size_t k = 0; k < t.size(); ++k) {
      auto r = raw.find(static_cast<std::uint8_t>(t.value(k, "FmtType")));
      if (r == raw.end()) continue;
      r->second.unit_ids = t.text(k, "UnitIds");
      r->second.mult_ids = t.text(k, "MultIds");
    }
  }
  for (auto& [id, r] : raw) {
    if (id == kFmt) continue;
    int instance_field = -1;
    for (std::size_t k = 0; k < r.type.fields.size(); ++k) {
      Field& f = r.type.fields[k];
      if (k < r.unit_ids.size()) {
        const char u = r.unit_ids[k];
        if (u == '#') instance_field = static_cast<int>(k);
        else if (auto it = units.find(u); it != units.end()) f.unit = it->second;
      }
      if (k < r.mult_ids.size())
        if (auto it = mults.find(r.mult_ids[k]); it != mults.end()) f.multiplier = it->second;
    }
    if (instance_field < 0 && r.unit_ids.empty())  // old logs: an "I" or "Instance" byte
      for (std::size_t k = 0; k < r.type.fields.size(); ++k)
        if ((r.type.fields[k].name == "I" || r.type.fields[k].name == "Instance") && r.type.fields[k].format == 'B')
          instance_field = static_cast<int>(k);
    const std::size_t n = r.type.length ? r.data.size() / r.type.length : 0;
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint8_t* rec = r.data.data() + k * r.type.length;
      const int inst = instance_field < 0 ? 0 : rec[r.type.fields[instance_field].offset];
      Type& t = log.types_[{r.type.name, inst}];
      if (t.name.empty()) {
        t = r.type;
        t.data_.clear();
      }
      t.data_.insert(t.data_.end(), rec, rec + r.type.length);
    }
  }
  if (const Type* msg = log.type("MSG"))
    for (std::size_t k = 0; k < msg->size(); ++k) log.messages_.push_back(msg->text(k, "Message"));
  return log;
}

const DataFlash::Type* DataFlash::type(const std::string& n, int instance) const {
  auto it = types_.find({n, instance});
  return it == types_.end() ? nullptr : &it->second;
}

std::optional<std::int64_t> DataFlash::utc_offset_ns(int leap_seconds) const {
  const Type* gps = type("GPS");
  if (!gps || !gps->has("GWk") || !gps->has("GMS") || !gps->has("Status")) return std::nullopt;
  std::vector<std::int64_t> offsets;
  for (std::size_t i = 0; i < gps->size(); ++i) {
    if (gps->value(i, "Status") < 3 || gps->value(i, "GWk") == 0) continue;
    const Timestamp utc = utc_from_gps_week(static_cast<int>(gps->value(i, "GWk")),
                                            static_cast<std::int64_t>(gps->value(i, "GMS")), leap_seconds);
    offsets.push_back(utc - static_cast<std::int64_t>(gps->time_us(i)) * 1000);
  }
  if (offsets.empty()) return std::nullopt;
  std::nth_element(offsets.begin(), offsets.begin() + offsets.size() / 2, offsets.end());
  return offsets[offsets.size() / 2];
}

std::vector<std::string> DataFlash::type_names() const {
  std::vector<std::string> out;
  for (const auto& [key, t] : types_)
    if (out.empty() || out.back() != key.first) out.push_back(key.first);
  return out;
}

}  // namespace skyfix
