// Fault injection: damages copies of real or simulated flight data the way flights damage
// them (a camera that writes half a file, a card that fills up, a sensor that glitches, a
// clock that jumps), so that tests can assert what the pipeline does with each fault.
//
//   faults::corrupt_header(dir / "f3.jpg");             // no decoder accepts it any more
//   faults::truncate(dir / "f7.png", 0.6);              // the first 60 % of its bytes
//   faults::set_csv_cell(log, 12, "gx", "nan");         // data row 12 (0-based, after the header)
//   faults::swap_csv_rows(log, 30, 31);                 // a timestamp that goes backwards
//   faults::ulog_set_field(ulg, "sensor_combined", 5, "gyro_rad[0]", NAN);
//
// Every function works in place on a file the test owns (a copy in a TempDir), and throws
// std::runtime_error when the file does not have what it was asked to damage.
#pragma once

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/ulog.h"

namespace skyfix::testing::faults {

inline std::vector<unsigned char> read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("faults: cannot read " + p.string());
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_bytes(const std::filesystem::path& p, const std::vector<unsigned char>& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  if (!out) throw std::runtime_error("faults: cannot write " + p.string());
}

// Overwrites the first 64 bytes (the magic and the first headers) with a fixed pattern.
inline void corrupt_header(const std::filesystem::path& p) {
  auto b = read_bytes(p);
  if (b.size() < 64) throw std::runtime_error("faults: " + p.string() + " is shorter than 64 bytes");
  for (std::size_t i = 0; i < 64; ++i) b[i] = static_cast<unsigned char>(0xA5 ^ i);
  write_bytes(p, b);
}

// Keeps the first `keep` fraction of the bytes (0 < keep < 1): a write that stopped.
inline void truncate(const std::filesystem::path& p, double keep) {
  const auto size = std::filesystem::file_size(p);
  std::filesystem::resize_file(p, static_cast<std::uintmax_t>(double(size) * keep));
}

// Keeps the first `bytes` bytes.
inline void truncate_at(const std::filesystem::path& p, std::uintmax_t bytes) {
  std::filesystem::resize_file(p, bytes);
}

inline void make_empty(const std::filesystem::path& p) { std::ofstream(p, std::ios::trunc); }

// CSV: the lines of a file, and data rows (0-based, counted after the header line).
inline std::vector<std::string> read_lines(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

inline void write_lines(const std::filesystem::path& p, const std::vector<std::string>& lines) {
  std::ofstream out(p, std::ios::trunc);
  for (const auto& l : lines) out << l << "\n";
}

inline void set_csv_cell(const std::filesystem::path& p, std::size_t row, const std::string& column,
                         const std::string& value) {
  auto lines = read_lines(p);
  if (lines.size() < row + 2)
    throw std::runtime_error("faults: " + p.string() + " has no data row " + std::to_string(row));
  const auto header = split_csv_line(lines[0]);
  std::size_t col = header.size();
  for (std::size_t c = 0; c < header.size(); ++c)
    if (header[c] == column) col = c;
  if (col == header.size()) throw std::runtime_error("faults: " + p.string() + " has no column " + column);
  auto cells = split_csv_line(lines[row + 1]);
  cells.at(col) = value;
  std::string line;
  for (std::size_t c = 0; c < cells.size(); ++c) line += (c ? "," : "") + cells[c];
  lines[row + 1] = line;
  write_lines(p, lines);
}

inline void swap_csv_rows(const std::filesystem::path& p, std::size_t a, std::size_t b) {
  auto lines = read_lines(p);
  std::swap(lines.at(a + 1), lines.at(b + 1));
  write_lines(p, lines);
}

inline void duplicate_csv_row(const std::filesystem::path& p, std::size_t row) {
  auto lines = read_lines(p);
  lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(row + 2), lines.at(row + 1));
  write_lines(p, lines);
}

// Cuts the file in the middle of its last line (a log whose writer was killed).
inline void cut_last_csv_row(const std::filesystem::path& p) {
  auto b = read_bytes(p);
  while (!b.empty() && b.back() == '\n') b.pop_back();
  std::size_t start = b.size();
  while (start > 0 && b[start - 1] != '\n') --start;
  b.resize(start + (b.size() - start) / 2);
  write_bytes(p, b);
}

// ULog: the byte offset of a topic's k-th data message body (after its msg_id), found by
// walking the file's message framing.
inline std::size_t ulog_sample_offset(const std::vector<unsigned char>& b, const std::string& topic, std::size_t k) {
  int id = -1;
  std::size_t seen = 0;
  for (std::size_t pos = 16; pos + 3 <= b.size();) {
    const std::size_t size = b[pos] | (b[pos + 1] << 8);
    const char type = static_cast<char>(b[pos + 2]);
    const std::size_t body = pos + 3;
    if (body + size > b.size()) break;
    if (type == 'A' && size > 3 && std::string(reinterpret_cast<const char*>(&b[body + 3]), size - 3) == topic)
      id = b[body + 1] | (b[body + 2] << 8);
    if (type == 'D' && id >= 0 && (b[body] | (b[body + 1] << 8)) == id && seen++ == k) return body + 2;
    pos = body + size;
  }
  throw std::runtime_error("faults: no sample " + std::to_string(k) + " of topic " + topic);
}

// Sets one field of a topic's k-th sample (its type as the log's format says).
inline void ulog_set_field(const std::filesystem::path& p, const std::string& topic, std::size_t k,
                           const std::string& field, double value) {
  const ULog log = ULog::read(p);
  const ULog::Topic* t = log.topic(topic);
  if (!t) throw std::runtime_error("faults: no topic " + topic);
  const ULog::Field* f = nullptr;
  for (const auto& x : t->fields)
    if (x.path == field) f = &x;
  if (!f) throw std::runtime_error("faults: topic " + topic + " has no field " + field);
  auto b = read_bytes(p);
  const std::size_t at = ulog_sample_offset(b, topic, k) + f->offset;
  if (f->type == "float") {
    const float v = static_cast<float>(value);
    std::memcpy(&b[at], &v, 4);
  } else if (f->type == "double") {
    std::memcpy(&b[at], &value, 8);
  } else if (f->type == "uint64_t") {
    const auto v = static_cast<std::uint64_t>(value);
    std::memcpy(&b[at], &v, 8);
  } else {
    throw std::runtime_error("faults: field type " + f->type + " is not supported");
  }
  write_bytes(p, b);
}

}  // namespace skyfix::testing::faults
