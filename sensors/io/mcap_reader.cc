#include "skyfix/sensors/io/mcap_reader.h"

#include <zlib.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstring>
#include <fstream>

#ifdef SKYFIX_HAVE_ZSTD
#include <zstd.h>
#endif
#ifdef SKYFIX_HAVE_LZ4
#include <lz4frame.h>
#endif

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/msg/message.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/mcap_format.h"

namespace skyfix {
namespace {

using namespace mcap;

// Little-endian fields of one record body; throws when it runs out.
class Fields {
 public:
  Fields(const char* p, std::size_t n, const std::string& what) : p_(p), end_(p + n), what_(what) {}
  template <class T>
  T num() {
    need(sizeof(T));
    T v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) v |= static_cast<T>(static_cast<unsigned char>(p_[i])) << (8 * i);
    p_ += sizeof(T);
    return v;
  }
  std::string str() {
    const auto n = num<std::uint32_t>();
    need(n);
    std::string s(p_, n);
    p_ += n;
    return s;
  }
  std::string bytes64() {
    const auto n = num<std::uint64_t>();
    need(n);
    std::string s(p_, n);
    p_ += n;
    return s;
  }
  void skip(std::size_t n) {
    need(n);
    p_ += n;
  }
  std::string rest() { return std::string(std::exchange(p_, end_), end_); }

 private:
  void need(std::uint64_t n) const {
    if (n > static_cast<std::uint64_t>(end_ - p_)) throw Error(what_ + ": a record ends before its fields do");
  }
  const char* p_;
  const char* end_;
  std::string what_;
};

std::string decompress(const std::string& how, const std::string& in, std::uint64_t size, const std::string& what) {
  if (how.empty()) return in;
#ifdef SKYFIX_HAVE_ZSTD
  if (how == "zstd") {
    std::string out(size, '\0');
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
    if (ZSTD_isError(n) || n != size) throw Error(what + ": a zstd chunk does not decompress");
    return out;
  }
#endif
#ifdef SKYFIX_HAVE_LZ4
  if (how == "lz4") {
    LZ4F_dctx* ctx = nullptr;
    LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION);
    std::string out(size, '\0');
    std::size_t out_n = out.size(), in_n = in.size();
    const std::size_t r = LZ4F_decompress(ctx, out.data(), &out_n, in.data(), &in_n, nullptr);
    LZ4F_freeDecompressionContext(ctx);
    if (LZ4F_isError(r) || out_n != size) throw Error(what + ": an lz4 chunk does not decompress");
    return out;
  }
#endif
  throw Error(what + ": chunks compressed with '" + how + "', which this build cannot read");
}

struct Reader {
  const std::set<std::string>& topics;
  std::string what;
  std::map<std::uint16_t, std::string> channel_topic;
  std::map<std::string, std::vector<McapMessage>> out;

  // Records from `data`; stops at one cut short when `lenient` (the file's tail).
  void records(const std::string& data, std::size_t at, bool lenient) {
    while (at + 9 <= data.size()) {
      const auto op = static_cast<unsigned char>(data[at]);
      std::uint64_t len = 0;
      for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(static_cast<unsigned char>(data[at + 1 + i])) << (8 * i);
      if (len > data.size() - at - 9) {
        if (lenient) return;
        throw Error(what + ": a record runs past the end of its chunk");
      }
      record(op, data.data() + at + 9, len);
      at += 9 + len;
      if (op == kDataEnd) return;  // the summary follows
    }
  }
  void record(unsigned char op, const char* p, std::size_t n) {
    Fields f(p, n, what);
    if (op == kChannel) {
      const auto id = f.num<std::uint16_t>();
      f.num<std::uint16_t>();
      channel_topic[id] = f.str();
    } else if (op == kMessage) {
      const auto id = f.num<std::uint16_t>();
      f.num<std::uint32_t>();
      const auto log_time = f.num<std::uint64_t>();
      f.num<std::uint64_t>();
      auto it = channel_topic.find(id);
      if (it == channel_topic.end()) throw Error(what + ": a message on channel " + std::to_string(id) + " before the channel");
      if (topics.empty() || topics.count(it->second)) out[it->second].push_back({log_time, f.rest()});
    } else if (op == kChunk) {
      f.skip(16);
      const auto size = f.num<std::uint64_t>();
      const auto crc = f.num<std::uint32_t>();
      const std::string how = f.str();
      const std::string body = decompress(how, f.bytes64(), size, what);
      if (crc != 0 && static_cast<std::uint32_t>(::crc32(0, reinterpret_cast<const Bytef*>(body.data()),
                                                         static_cast<uInt>(body.size()))) != crc)
        throw Error(what + ": a chunk's CRC does not match: the file is damaged");
      records(body, 0, false);
    }
  }
};

}  // namespace

std::map<std::string, std::vector<McapMessage>> read_mcap_messages(const std::filesystem::path& file,
                                                                   const std::set<std::string>& topics) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error("cannot read " + file.string());
  const std::string data((std::istreambuf_iterator<char>(in)), {});
  if (data.size() < 8 || std::memcmp(data.data(), kMagic, 8) != 0)
    throw Error(file.string() + " is not an MCAP file (no MCAP magic at its start)");
  Reader r{topics, file.string(), {}, {}};
  r.records(data, 8, true);
  for (auto& [_, v] : r.out)
    std::stable_sort(v.begin(), v.end(), [](const McapMessage& a, const McapMessage& b) { return a.log_time < b.log_time; });
  return std::move(r.out);
}

std::size_t mcap_topic_to_csv(const std::vector<McapMessage>& messages, const std::filesystem::path& csv) {
  CsvWriter w;
  w.open(csv);
  std::vector<std::string> columns;
  std::vector<std::string> row;
  for (const auto& m : messages) {
    const auto j = nlohmann::ordered_json::parse(m.data, nullptr, false);
    if (!j.is_object()) throw Error(csv.string() + ": a recorded message is not a JSON object");
    if (columns.empty()) {
      columns.push_back("timestamp_ns");
      for (const auto& [k, _] : j.items()) columns.push_back(k);
      w.write(columns);
    }
    row.assign(1, std::to_string(m.log_time));
    for (std::size_t k = 1; k < columns.size(); ++k) {
      const auto it = j.find(columns[k]);
      if (it == j.end() || it->is_null()) row.emplace_back();
      else if (it->is_string()) row.push_back(it->get<std::string>());
      else if (it->is_number()) row.push_back(format_number(it->get<double>()));
      else row.push_back(it->dump());
    }
    w.write(row);
  }
  if (columns.empty()) w.write({"timestamp_ns"});
  w.close();
  return messages.size();
}

}  // namespace skyfix
