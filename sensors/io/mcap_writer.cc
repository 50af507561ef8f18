#include "skyfix/sensors/io/mcap_writer.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/statvfs.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <tuple>

#ifdef SKYFIX_HAVE_ZSTD
#include <zstd.h>
#endif
#ifdef SKYFIX_HAVE_LZ4
#include <lz4frame.h>
#endif

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/log.h"
#include "skyfix/sensors/io/mcap_format.h"

namespace skyfix {
namespace {

using namespace mcap;

// Little-endian serialization of the specification's types.
struct Bytes {
  std::string s;
  void u8(std::uint8_t v) { s.push_back(static_cast<char>(v)); }
  void u16(std::uint16_t v) { le(v, 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void str(const std::string& v) {
    u32(static_cast<std::uint32_t>(v.size()));
    s += v;
  }
  void map(const std::map<std::string, std::string>& m) {
    Bytes b;
    for (const auto& [k, v] : m) b.str(k), b.str(v);
    str(b.s);
  }
  void le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
};

std::string record(std::uint8_t op, const std::string& body) {
  Bytes b;
  b.u8(op);
  b.u64(body.size());
  b.s += body;
  return b.s;
}

std::uint32_t crc32_of(const std::string& s, std::uint32_t crc = 0) {
  return static_cast<std::uint32_t>(
      ::crc32(crc, reinterpret_cast<const Bytef*>(s.data()), static_cast<uInt>(s.size())));
}

std::string supported(const std::string& c) {
#ifdef SKYFIX_HAVE_ZSTD
  if (c == "zstd") return c;
#endif
#ifdef SKYFIX_HAVE_LZ4
  if (c == "lz4") return c;
#endif
  return "";
}

std::string compress(const std::string& how, const std::string& in) {
#ifdef SKYFIX_HAVE_ZSTD
  if (how == "zstd") {
    std::string out(ZSTD_compressBound(in.size()), '\0');
    const std::size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), 3);
    if (ZSTD_isError(n)) throw Error(std::string("zstd: ") + ZSTD_getErrorName(n));
    out.resize(n);
    return out;
  }
#endif
#ifdef SKYFIX_HAVE_LZ4
  if (how == "lz4") {
    std::string out(LZ4F_compressFrameBound(in.size(), nullptr), '\0');
    const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), nullptr);
    if (LZ4F_isError(n)) throw Error(std::string("lz4: ") + LZ4F_getErrorName(n));
    out.resize(n);
    return out;
  }
#endif
  (void)how;
  return in;
}

}  // namespace

McapWriter::McapWriter(const std::filesystem::path& file, const McapOptions& o)
    : path_(file), o_(o), compression_(supported(o.compression)) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  f_ = std::fopen(file.c_str(), "wb");
  if (!f_) throw Error("cannot create '" + file.string() + "': " + std::strerror(errno));
  fd_ = ::fileno(f_);
  Bytes h;
  h.str(o_.profile);
  h.str(o_.library);
  if (!put(std::string(kMagic, sizeof kMagic) + record(kHeader, h.s)))
    throw Error("cannot write '" + file.string() + "': " + error_);
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (const std::exception& e) {
    SKYFIX_LOG_ERROR("{}: {}", path_.string(), e.what());
  }
}

std::uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  for (const auto& s : schemas_)
    if (s.name == name && s.encoding == encoding && s.data == data) return s.id;
  if (schemas_.size() >= 65534) throw Error(path_.string() + ": more than 65534 schemas");
  schemas_.push_back({static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding, data});
  announced_schema_.push_back(0);
  return schemas_.back().id;
}

std::uint16_t McapWriter::add_channel(const std::string& topic, std::uint16_t schema_id,
                                      const std::string& message_encoding,
                                      const std::map<std::string, std::string>& metadata) {
  if (schema_id > schemas_.size()) throw Error(path_.string() + ": no schema " + std::to_string(schema_id));
  if (channels_.size() >= 65535) throw Error(path_.string() + ": more than 65535 channels");
  channels_.push_back({static_cast<std::uint16_t>(channels_.size()), schema_id, topic, message_encoding, metadata});
  announced_channel_.push_back(0);
  return channels_.back().id;
}

std::string McapWriter::schema_record(const Schema& s) const {
  Bytes b;
  b.u16(s.id);
  b.str(s.name);
  b.str(s.encoding);
  b.str(s.data);
  return record(kSchema, b.s);
}

std::string McapWriter::channel_record(const Channel& c) const {
  Bytes b;
  b.u16(c.id);
  b.u16(c.schema_id);
  b.str(c.topic);
  b.str(c.encoding);
  b.map(c.metadata);
  return record(kChannel, b.s);
}

void McapWriter::write(std::uint16_t channel, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                       const void* data, std::size_t size) {
  if (closed_) throw Error(path_.string() + ": write after close");
  if (channel >= channels_.size()) throw Error(path_.string() + ": no channel " + std::to_string(channel));
  if (failed()) {
    ++dropped_;
    return;
  }
  const Channel& c = channels_[channel];
  if (c.schema_id && !announced_schema_[c.schema_id - 1]) {
    chunk_ += schema_record(schemas_[c.schema_id - 1]);
    announced_schema_[c.schema_id - 1] = 1;
  }
  if (!announced_channel_[channel]) {
    chunk_ += channel_record(c);
    announced_channel_[channel] = 1;
  }
  chunk_index_[channel].emplace_back(log_time_ns, chunk_.size());
  Bytes m;
  m.u16(channel);
  m.u32(sequence_++);
  m.u64(log_time_ns);
  m.u64(publish_time_ns);
  m.s.append(static_cast<const char*>(data), size);
  chunk_ += record(kMessage, m.s);
  if (!chunk_has_messages_ || log_time_ns < chunk_start_) chunk_start_ = log_time_ns;
  if (!chunk_has_messages_ || log_time_ns > chunk_end_) chunk_end_ = log_time_ns;
  if (!messages_ || log_time_ns < first_time_) first_time_ = log_time_ns;
  if (!messages_ || log_time_ns > last_time_) last_time_ = log_time_ns;
  chunk_has_messages_ = true;
  ++messages_;
  ++channel_counts_[channel];
  if (chunk_.size() >= o_.chunk_bytes) flush_chunk();
}

bool McapWriter::room_for(std::uint64_t bytes) {
  const std::uint64_t want = offset_ + bytes + o_.reserve_bytes;
  // A file size limit (ulimit -f) is a full disk too, one fallocate does not see.
  rlimit limit{};
  if (::getrlimit(RLIMIT_FSIZE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY && want > limit.rlim_cur) {
    error_ = "no room for the next chunk (the file size limit, " + std::to_string(limit.rlim_cur) + " bytes)";
    return false;
  }
  if (want <= allocated_) return true;
  // Blocks beyond the end of the file, the size unchanged: the summary always has room.
  if (::fallocate(fd_, FALLOC_FL_KEEP_SIZE, static_cast<off_t>(allocated_), static_cast<off_t>(want - allocated_)) ==
      0) {
    allocated_ = want;
    return true;
  }
  if (errno == EOPNOTSUPP) {  // a file system without it: the free space, then write and see
    struct statvfs fs {};
    if (::fstatvfs(fd_, &fs) == 0 && static_cast<std::uint64_t>(fs.f_bavail) * fs.f_frsize < want - offset_) {
      error_ = "no room for the next chunk (the disk is full)";
      return false;
    }
    allocated_ = want;
    return true;
  }
  error_ = std::string("no room for the next chunk (") + std::strerror(errno) + ")";
  return false;
}

bool McapWriter::put(const std::string& bytes) {
  if (std::fwrite(bytes.data(), 1, bytes.size(), f_) != bytes.size()) {
    if (error_.empty()) error_ = std::strerror(errno);
    return false;
  }
  offset_ += bytes.size();
  crc_ = crc32_of(bytes, crc_);
  return true;
}

void McapWriter::flush_chunk() {
  if (chunk_.empty() || failed()) return;
  const std::string packed = compress(compression_, chunk_);
  Bytes b;
  b.u64(chunk_has_messages_ ? chunk_start_ : 0);
  b.u64(chunk_has_messages_ ? chunk_end_ : 0);
  b.u64(chunk_.size());
  b.u32(crc32_of(chunk_));
  b.str(compression_);
  b.u64(packed.size());
  b.s += packed;
  const std::string chunk = record(kChunk, b.s);
  ChunkIndex ix{chunk_has_messages_ ? chunk_start_ : 0, chunk_has_messages_ ? chunk_end_ : 0, offset_, chunk.size(), 0,
                packed.size(), chunk_.size(), {}};
  std::string indexes;
  for (const auto& [channel, entries] : chunk_index_) {
    Bytes e, r;
    for (const auto& [t, at] : entries) e.u64(t), e.u64(at);
    r.u16(channel);
    r.str(e.s);
    ix.index_offsets[channel] = offset_ + chunk.size() + indexes.size();
    indexes += record(kMessageIndex, r.s);
  }
  ix.index_length = indexes.size();
  if (!room_for(chunk.size() + indexes.size()) || !put(chunk + indexes)) {
    // Nothing of this chunk counts; the file ends at the last complete one.
    for (const auto& [channel, entries] : chunk_index_) {
      channel_counts_[channel] -= entries.size();
      messages_ -= entries.size();
      dropped_ += entries.size();
    }
    std::fflush(f_);
    if (::ftruncate(fd_, static_cast<off_t>(chunks_.empty() ? offset_ : chunks_.back().offset + chunks_.back().length +
                                                                            chunks_.back().index_length)) != 0) {
      SKYFIX_LOG_ERROR("{}: cannot truncate after a failed write: {}", path_.string(), std::strerror(errno));
    }
    SKYFIX_LOG_ERROR("{}: {}; the file ends at the last complete chunk ({} messages)", path_.string(), error_,
                     messages_);
  } else {
    chunks_.push_back(ix);
  }
  chunk_.clear();
  chunk_index_.clear();
  chunk_has_messages_ = false;
}

void McapWriter::close() {
  if (closed_) return;
  flush_chunk();
  closed_ = true;
  // After a failed chunk the file position may be past what counts: start again at its end.
  if (failed()) {
    const std::uint64_t end = chunks_.empty() ? offset_ : chunks_.back().offset + chunks_.back().length +
                                                               chunks_.back().index_length;
    std::fflush(f_);
    std::fseek(f_, static_cast<long>(end), SEEK_SET);
    offset_ = end;
    crc_ = 0;  // the DataEnd's CRC is not known then: 0 says so
  }
  Bytes de;
  de.u32(failed() ? 0 : crc_);
  std::string out = record(kDataEnd, de.s);
  const std::uint64_t summary_start = offset_ + out.size();
  std::string summary;
  std::vector<std::tuple<std::uint8_t, std::uint64_t, std::uint64_t>> groups;
  auto group = [&](std::uint8_t op, const std::string& records) {
    if (records.empty()) return;
    groups.emplace_back(op, summary_start + summary.size(), records.size());
    summary += records;
  };
  std::string s;
  for (const auto& x : schemas_) s += schema_record(x);
  group(kSchema, s);
  s.clear();
  for (const auto& x : channels_) s += channel_record(x);
  group(kChannel, s);
  Bytes st;
  st.u64(messages_);
  st.u16(static_cast<std::uint16_t>(schemas_.size()));
  st.u32(static_cast<std::uint32_t>(channels_.size()));
  st.u32(0);  // attachments
  st.u32(0);  // metadata
  st.u32(static_cast<std::uint32_t>(chunks_.size()));
  st.u64(messages_ ? first_time_ : 0);
  st.u64(messages_ ? last_time_ : 0);
  Bytes counts;
  for (const auto& [channel, n] : channel_counts_)
    if (n) counts.u16(channel), counts.u64(n);
  st.str(counts.s);
  group(kStatistics, record(kStatistics, st.s));
  s.clear();
  for (const auto& c : chunks_) {
    Bytes b, offsets;
    b.u64(c.start_time);
    b.u64(c.end_time);
    b.u64(c.offset);
    b.u64(c.length);
    for (const auto& [channel, at] : c.index_offsets) offsets.u16(channel), offsets.u64(at);
    b.str(offsets.s);
    b.u64(c.index_length);
    b.str(compression_);
    b.u64(c.compressed);
    b.u64(c.uncompressed);
    s += record(kChunkIndex, b.s);
  }
  group(kChunkIndex, s);
  const std::uint64_t offsets_start = summary_start + summary.size();
  std::string offsets;
  for (const auto& [op, start, length] : groups) {
    Bytes b;
    b.u8(op);
    b.u64(start);
    b.u64(length);
    offsets += record(kSummaryOffset, b.s);
  }
  // The footer's CRC covers the summary, the offsets and the footer up to its own field.
  Bytes foot;
  foot.u64(summary.empty() ? 0 : summary_start);
  foot.u64(offsets.empty() ? 0 : offsets_start);
  const std::string footer_head = record(kFooter, foot.s + std::string(4, '\0')).substr(0, 1 + 8 + 16);
  const std::uint32_t crc = crc32_of(summary + offsets + footer_head);
  foot.u32(crc);
  out += summary + offsets + record(kFooter, foot.s) + std::string(kMagic, sizeof kMagic);
  // The blocks kept in reserve beyond the end are given back.
  const bool ok = put(out) && std::fflush(f_) == 0 && ::ftruncate(fd_, static_cast<off_t>(offset_)) == 0;
  const bool shut = std::fclose(f_) == 0;
  f_ = nullptr;
  if (!ok || !shut) throw Error("cannot finish '" + path_.string() + "': " + (error_.empty() ? "close failed" : error_));
}

}  // namespace skyfix
