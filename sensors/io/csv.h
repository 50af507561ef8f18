// CSV tables: reading logs with a header row, writing sinks' output.
//
//   CsvTable t = CsvTable::read("flight.csv");        // throws Error "flight.csv:12: ..."
//   const int lat = t.require_column("lat");
//   for (std::size_t r = 0; r < t.rows(); ++r) std::optional<double> v = t.number(r, lat);
//
// Fields are separated by commas; double quotes protect commas and quotes ("" inside quotes).
// Blank lines and lines starting with '#' are skipped. An empty cell is a missing value.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace skyfix {

class CsvTable {
 public:
  // delimiter ',' or ' ' (any run of spaces and tabs). `columns`, when given, name the
  // fields and the file's first line is skipped (for files whose header is not usable).
  // `lenient`: a line whose field count differs from the header's (a row cut short, a
  // stray delimiter) is left out and listed in bad_lines() instead of throwing.
  static CsvTable read(const std::filesystem::path& file, char delimiter = ',',
                       const std::vector<std::string>& columns = {}, bool lenient = false);
  static CsvTable parse(const std::string& text, const std::string& name, char delimiter = ',',
                        const std::vector<std::string>& columns = {}, bool lenient = false);
  // The header alone (the first line that is not blank or a comment), without reading the
  // rows: `columns` when given. Throws Error when the file cannot be read or has no header.
  static std::vector<std::string> read_header(const std::filesystem::path& file, char delimiter = ',',
                                              const std::vector<std::string>& columns = {});
  struct BadLine {
    int line;             // 1-based line in the file
    std::string problem;  // "3 fields, but the header has 5"
  };
  const std::vector<BadLine>& bad_lines() const { return bad_lines_; }

  const std::vector<std::string>& header() const { return header_; }
  std::size_t rows() const { return rows_.size(); }
  int column(std::string_view name) const;          // -1 when absent
  // The first of `candidates` (lower case) that a header names, ignoring case and spaces; -1.
  int column_of_any(const std::vector<std::string>& candidates) const;
  int require_column(std::string_view name) const;  // throws Error naming the file and the columns
  const std::string& cell(std::size_t row, int col) const;
  // The cell as a number; nullopt when empty; throws Error "file:line: column 'x': 'abc' is not a number".
  std::optional<double> number(std::size_t row, int col) const;
  // The cell as a 64-bit integer, exact (nanosecond timestamps since the epoch need 61 bits; a
  // double keeps 53); a cell with a fraction or exponent is rounded. Errors as number().
  std::optional<std::int64_t> integer(std::size_t row, int col) const;
  // The cells `cols` of `row` as finite numbers, into `v`: kOk; kEmpty when one is empty (no
  // sample in this row); kNotANumber or kNotFinite (NaN, Inf) with `problem` as
  // "file:line: column 'x': ...".
  enum class Cells { kOk, kEmpty, kNotANumber, kNotFinite };
  Cells numbers(std::size_t row, const std::vector<int>& cols, std::vector<double>& v, std::string& problem) const;
  int line(std::size_t row) const { return lines_[row]; }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
  std::vector<int> lines_;
  std::vector<BadLine> bad_lines_;
};

// Splits one CSV line into fields (quotes handled).
std::vector<std::string> split_csv_line(const std::string& line);

class CsvWriter {
 public:
  CsvWriter() = default;
  // Creates parent directories; throws Error when the file cannot be written.
  void open(const std::filesystem::path& file);
  void write(const std::vector<std::string>& cells);
  void flush() { out_.flush(); }
  bool is_open() const { return out_.is_open(); }
  void close();

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

}  // namespace skyfix
