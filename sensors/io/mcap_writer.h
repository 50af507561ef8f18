// MCAP files (the open container format that Foxglove, ROS 2 bags and PlotJuggler read; the
// specification: https://mcap.dev/spec, format version 0). Written from the specification here,
// not from a copy of any implementation.
//
//   McapWriter w("run.mcap", {});
//   const auto s = w.add_schema("foxglove.LocationFix", "jsonschema", schema_json);
//   const auto c = w.add_channel("/vgps/fix", s, "json");
//   w.write(c, t_ns, t_ns, json.data(), json.size());
//   w.close();                       // the summary: schemas, channels, statistics, chunk index
//
// The file: magic, Header, then Chunks of Schema, Channel and Message records (each chunk
// followed by its Message Index records), DataEnd, the Summary (every Schema and Channel, one
// Statistics, a Chunk Index per chunk), the Summary Offsets, the Footer and the magic again.
// Chunks are compressed with zstd or lz4 when the library was built with them ("" otherwise),
// and every chunk and the summary carry their CRC32.
//
// A full disk does not lose the file: room for the summary is kept allocated ahead of the data
// (fallocate), a chunk that cannot get room is not written, and close() then writes a valid
// summary of what the file holds; `failed()` and `error()` say what happened, and the messages
// after it are counted in `dropped()`.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace skyfix {

struct McapOptions {
  std::size_t chunk_bytes = 1 << 20;  // uncompressed records per chunk before it is written
  std::string compression = "zstd";   // zstd | lz4 | "" (none); an unavailable one falls back to ""
  std::string profile;                // the Header's profile ("" for none; "ros2" for ROS 2 messages)
  std::string library = "skyfix";
  std::uint64_t reserve_bytes = 8 << 20;  // kept allocated ahead of the data for the summary
};

class McapWriter {
 public:
  // Throws Error naming the file when it cannot be created.
  McapWriter(const std::filesystem::path& file, const McapOptions& o = {});
  ~McapWriter();  // close(), errors logged, not thrown
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // The same schema (name, encoding, data) twice returns the same id.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  // schema_id 0: no schema.
  std::uint16_t add_channel(const std::string& topic, std::uint16_t schema_id, const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  void write(std::uint16_t channel, std::uint64_t log_time_ns, std::uint64_t publish_time_ns, const void* data,
             std::size_t size);
  // Writes the last chunk and the summary; the file is complete after it. Throws Error when the
  // summary cannot be written.
  void close();

  bool failed() const { return !error_.empty(); }
  const std::string& error() const { return error_; }
  std::uint64_t messages() const { return messages_; }  // written (in complete chunks or the open one)
  std::uint64_t dropped() const { return dropped_; }    // after a failure
  std::uint64_t bytes() const { return offset_; }
  const std::string& compression() const { return compression_; }  // the one in use

 private:
  struct Schema {
    std::uint16_t id;
    std::string name, encoding, data;
  };
  struct Channel {
    std::uint16_t id, schema_id;
    std::string topic, encoding;
    std::map<std::string, std::string> metadata;
  };
  struct ChunkIndex {
    std::uint64_t start_time, end_time, offset, length, index_length, compressed, uncompressed;
    std::map<std::uint16_t, std::uint64_t> index_offsets;
  };
  void flush_chunk();
  bool put(const std::string& bytes);  // appends to the file; false (and error_) on failure
  bool room_for(std::uint64_t bytes);  // keeps reserve_bytes allocated beyond offset_ + bytes
  std::string schema_record(const Schema& s) const;
  std::string channel_record(const Channel& c) const;

  std::filesystem::path path_;
  McapOptions o_;
  std::string compression_;
  std::FILE* f_ = nullptr;
  int fd_ = -1;
  std::uint64_t offset_ = 0, allocated_ = 0;
  std::uint32_t crc_ = 0;  // of every byte written so far (the DataEnd's)
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  // The open chunk: its records, what it announced, its messages' offsets per channel.
  std::string chunk_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  bool chunk_has_messages_ = false;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::vector<char> announced_schema_, announced_channel_;  // written into a chunk already
  std::vector<ChunkIndex> chunks_;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::uint64_t messages_ = 0, dropped_ = 0, first_time_ = 0, last_time_ = 0;
  std::uint32_t sequence_ = 0;
  std::string error_;
  bool closed_ = false;
};

}  // namespace skyfix
