#include "skyfix/sensors/io/csv.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"

namespace skyfix {

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cur += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(trim(cur));
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(trim(cur));
  return out;
}

CsvTable CsvTable::read(const std::filesystem::path& file, char delimiter, const std::vector<std::string>& columns,
                        bool lenient) {
  std::ifstream in(file);
  if (!in) throw Error("cannot open CSV file '" + file.string() + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), file.string(), delimiter, columns, lenient);
}

namespace {
std::vector<std::string> split_whitespace(const std::string& line);
}  // namespace

std::vector<std::string> CsvTable::read_header(const std::filesystem::path& file, char delimiter,
                                               const std::vector<std::string>& columns) {
  std::ifstream in(file);
  if (!in) throw Error("cannot open CSV file '" + file.string() + "'");
  if (!columns.empty()) return columns;
  for (std::string line; std::getline(in, line);) {
    const std::string s = trim(line);
    if (s.empty() || s[0] == '#') continue;
    return delimiter == ' ' ? split_whitespace(line) : split_csv_line(line);
  }
  throw Error(file.string() + ": empty CSV file (a header row is required)");
}

namespace {
std::vector<std::string> split_whitespace(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream ss(line);
  std::string f;
  while (ss >> f) out.push_back(f);
  return out;
}
}  // namespace

CsvTable CsvTable::parse(const std::string& text, const std::string& name, char delimiter,
                         const std::vector<std::string>& columns, bool lenient) {
  CsvTable t;
  t.name_ = name;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  bool skip_header = !columns.empty();
  if (skip_header) t.header_ = columns;
  while (std::getline(in, line)) {
    ++n;
    const std::string s = trim(line);
    if (s.empty() || s[0] == '#') continue;
    if (skip_header) {
      skip_header = false;
      continue;
    }
    auto fields = delimiter == ' ' ? split_whitespace(line) : split_csv_line(line);
    if (t.header_.empty()) {
      t.header_ = std::move(fields);
      continue;
    }
    if (fields.size() != t.header_.size()) {
      const std::string problem =
          std::to_string(fields.size()) + " fields, but the header has " + std::to_string(t.header_.size());
      if (!lenient) throw Error(name + ":" + std::to_string(n) + ": " + problem);
      t.bad_lines_.push_back({n, problem});
      continue;
    }
    t.rows_.push_back(std::move(fields));
    t.lines_.push_back(n);
  }
  if (t.header_.empty()) throw Error(name + ": empty CSV file (a header row is required)");
  return t;
}

int CsvTable::column_of_any(const std::vector<std::string>& candidates) const {
  for (const auto& c : candidates)
    for (std::size_t i = 0; i < header_.size(); ++i)
      if (to_lower(trim(header_[i])) == c) return static_cast<int>(i);
  return -1;
}

int CsvTable::column(std::string_view name) const {
  for (std::size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == name) return static_cast<int>(i);
  return -1;
}

int CsvTable::require_column(std::string_view name) const {
  const int c = column(name);
  if (c < 0)
    throw Error(name_ + ":1: no column '" + std::string(name) + "'" + did_you_mean(name, header_) +
                " (columns: " + join(header_, ", ") + ")");
  return c;
}

const std::string& CsvTable::cell(std::size_t row, int col) const { return rows_.at(row).at(col); }

std::optional<double> CsvTable::number(std::size_t row, int col) const {
  const std::string& s = cell(row, col);
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0')
    throw Error(name_ + ":" + std::to_string(lines_[row]) + ": column '" + header_[col] + "': '" + s +
                "' is not a number");
  return v;
}

CsvTable::Cells CsvTable::numbers(std::size_t row, const std::vector<int>& cols, std::vector<double>& v,
                                  std::string& problem) const {
  v.clear();
  for (int c : cols) {
    const std::string& s = cell(row, c);
    if (s.empty()) return Cells::kEmpty;
    char* end = nullptr;
    const double x = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0') {
      problem = name_ + ":" + std::to_string(lines_[row]) + ": column '" + header_[c] + "': '" + s + "' is not a number";
      return Cells::kNotANumber;
    }
    if (!std::isfinite(x)) {
      problem = name_ + ":" + std::to_string(lines_[row]) + ": column '" + header_[c] + "': " + s;
      return Cells::kNotFinite;
    }
    v.push_back(x);
  }
  return Cells::kOk;
}

std::optional<std::int64_t> CsvTable::integer(std::size_t row, int col) const {
  const std::string& s = cell(row, col);
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (end != s.c_str() && *end == '\0' && errno == 0) return static_cast<std::int64_t>(v);
  return static_cast<std::int64_t>(std::llround(*number(row, col)));
}

void CsvWriter::open(const std::filesystem::path& file) {
  path_ = file;
  std::error_code ec;
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path(), ec);
  out_.open(file, std::ios::trunc);
  if (!out_) throw Error("cannot write '" + file.string() + "': check that the directory exists and is writable");
}

void CsvWriter::write(const std::vector<std::string>& cells) {
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i) out_ << ',';
    const std::string& c = cells[i];
    if (c.find_first_of(",\"\n") != std::string::npos) {
      out_ << '"';
      for (char ch : c) out_ << (ch == '"' ? "\"\"" : std::string(1, ch));
      out_ << '"';
    } else {
      out_ << c;
    }
  }
  out_ << '\n';
  if (!out_) throw Error("write to '" + path_.string() + "' failed (disk full?)");
}

void CsvWriter::close() {
  if (!out_.is_open()) return;
  out_.close();
  if (out_.fail()) throw Error("closing '" + path_.string() + "' failed (disk full?)");
}

}  // namespace skyfix
