// ArduPilot DataFlash logs (.BIN): message types, their formats (the log's own FMT records),
// units and multipliers (FMTU, UNIT, MULT), and records.
//
//   DataFlash log = DataFlash::read("00000042.BIN");
//   const DataFlash::Type* gps = log.type("GPS");
//   for (std::size_t i = 0; i < gps->size(); ++i) {
//     double t_us = gps->time_us(i), lat = gps->value(i, "Lat");    // degrees: 'L' is scaled
//   }
//
// A record is 0xA3 0x95, its type id, and the fields its FMT gives. Values are as the format
// scales them (pymavlink's DFReader does the same): c, C, e, E in hundredths, L in 1e-7
// degrees; the FMTU multipliers are reported (unit(), multiplier()), not applied. A type whose
// records carry an instance field ("I", "Instance", or the FMTU's instance column) has one
// series per instance. See ArduPilot's "Onboard Log" docs (libraries/AP_Logger).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace skyfix {

class DataFlash {
 public:
  struct Field {
    std::string name;
    char format = 0;  // the FMT format character
    std::size_t offset = 0;
    std::string unit;        // FMTU/UNIT ("deg", "m"), empty when the log has none
    double multiplier = 0;   // FMTU/MULT; 0 when the log has none
  };
  class Type {
   public:
    std::string name;
    std::uint8_t id = 0;
    std::size_t length = 0;  // a record's bytes after the 3-byte header
    std::vector<Field> fields;

    std::size_t size() const { return length ? data_.size() / length : 0; }
    // TimeUS, or TimeMS x 1000 in old logs; throws Error when the type has neither.
    std::uint64_t time_us(std::size_t i) const;
    // A numeric field of record i; throws Error naming the type and its fields when absent.
    double value(std::size_t i, const std::string& field) const;
    std::string text(std::size_t i, const std::string& field) const;  // n, N, Z fields
    bool has(const std::string& field) const;
    const Field& field(const std::string& name) const;

   private:
    friend class DataFlash;
    std::vector<std::uint8_t> data_;
  };

  // Throws Error "file: offset N: ..." on a malformed file. A log cut short keeps every
  // complete record (truncated_at() says where the incomplete one starts); bytes between records
  // that are not a header (a corrupt stretch) are skipped and counted in skipped_bytes().
  static DataFlash read(const std::filesystem::path& file);
  static DataFlash parse(const std::vector<std::uint8_t>& bytes, const std::string& name);
  std::size_t truncated_at() const { return truncated_at_; }
  std::size_t skipped_bytes() const { return skipped_; }

  // Records of `name` (with `instance` when the type has an instance field); null when none.
  const Type* type(const std::string& name, int instance = 0) const;
  std::vector<std::string> type_names() const;
  // UTC - boot time (ns) from the GPS records with a 3D fix (GWk, GMS against TimeUS), their
  // median; nullopt when the log has none. `leap_seconds`: GPS - UTC.
  std::optional<std::int64_t> utc_offset_ns(int leap_seconds = 18) const;
  // Log text (MSG records), in order.
  const std::vector<std::string>& messages() const { return messages_; }

 private:
  std::map<std::pair<std::string, int>, Type> types_;
  std::vector<std::string> messages_;
  std::size_t truncated_at_ = 0, skipped_ = 0;
};

}  // namespace skyfix
