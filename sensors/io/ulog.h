// PX4 ULog files: topics, their formats (parsed from the log itself) and samples.
//
//   ULog log = ULog::read("flight.ulg");
//   const ULog::Topic* gps = log.topic("vehicle_gps_position");
//   for (std::size_t i = 0; i < gps->size(); ++i) {
//     double t_us = gps->timestamp_us(i), lat = gps->value(i, "lat") * 1e-7;
//   }
//
// Formats are read from the log's own F messages, so logs from any PX4 version work. Nested
// types and arrays are flattened to field paths: "q[0]", "accelerometer_m_s2[2]",
// "nested.field". Padding fields are skipped. See the PX4 "ULog File Format" document.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace skyfix {

class ULog {
 public:
  struct Field {
    std::string path;   // "q[0]"
    std::string type;   // "float", "uint64_t", ...
    std::size_t offset = 0;
  };
  class Topic {
   public:
    std::string name;
    int multi_id = 0;
    std::vector<Field> fields;
    std::size_t sample_size = 0;

    std::size_t size() const { return data_.size() / std::max<std::size_t>(1, sample_size); }
    std::uint64_t timestamp_us(std::size_t i) const;
    // A field as a double; throws Error naming the topic and listing its fields when absent.
    double value(std::size_t i, const std::string& field) const;
    bool has(const std::string& field) const;

   private:
    friend class ULog;
    const Field& field(const std::string& path) const;
    std::vector<std::uint8_t> data_;
    std::map<std::string, std::size_t> index_;
  };

  // Throws Error "file: offset N: ..." on a malformed file. A file cut short (a crash, a full
  // card) keeps every complete message: truncated_at() says where the incomplete one starts.
  static ULog read(const std::filesystem::path& file);
  // The same from bytes in memory; `name` stands for the file in messages.
  static ULog parse(const std::vector<std::uint8_t>& bytes, const std::string& name);
  // The offset of an incomplete last message; 0 when the file ends on a message boundary.
  std::size_t truncated_at() const { return truncated_at_; }

  // The topic with `name` and `multi_id`; null when the log has none.
  const Topic* topic(const std::string& name, int multi_id = 0) const;
  std::vector<const Topic*> topics() const;
  // Info messages ("ver_hw", "sys_name", ...), as text.
  const std::map<std::string, std::string>& info() const { return info_; }
  std::uint64_t start_time_us() const { return start_us_; }
  const std::vector<std::string>& log_messages() const { return messages_; }

 private:
  std::map<std::pair<std::string, int>, Topic> topics_;
  std::map<std::string, std::string> info_;
  std::vector<std::string> messages_;
  std::uint64_t start_us_ = 0;
  std::size_t truncated_at_ = 0;
};

}  // namespace skyfix
