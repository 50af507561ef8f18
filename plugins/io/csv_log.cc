// csv_log: a timestamped CSV log as typed sensor streams.
//
// Each output port is fed from the columns listed in the parameter of the same name; a row
// emits on a port only when all of that port's cells are filled, so one file can hold
// several rates (blank cells where a sensor had no sample).
// Over 250 lines: one port per message type, each with its column parameters, their docs and
// checks; reading the table is sensors/io/csv.h.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <optional>

#include "skyfix/core/base/strings.h"
#include "skyfix/core/msg/basic.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/plugins/io/io_nodes.h"
#include "skyfix/sensors/io/csv.h"

namespace skyfix::io {
namespace {

class CsvLog final : public Node {
 public:
  struct Options {
    std::filesystem::path path;
    std::string time_column = "timestamp_ns";
    std::string time_unit = "ns";
    double frame_rate_hz = 30;
    std::string delimiter = "comma";
    std::vector<std::string> columns;
    std::vector<std::string> imu, baro, gnss, attitude, scalar, vector;

    static void declare(Schema<Options>& s) {
      s.param("path", &Options::path).reads_file().required().doc("the CSV file (header row, comma-separated)");
      s.param("time_column", &Options::time_column).doc("column holding the sample time");
      s.param("time_unit", &Options::time_unit)
          .choices({"ns", "us", "ms", "s", "frames"})
          .doc("unit of time_column; frames: a frame index, timed by frame_rate_hz");
      s.param("frame_rate_hz", &Options::frame_rate_hz)
          .range(1e-3, 1e6)
          .unit("Hz")
          .doc("frames per second when time_unit = \"frames\"");
      s.param("delimiter", &Options::delimiter)
          .choices({"comma", "whitespace"})
          .doc("field separator: comma (CSV, with quotes) or any run of spaces/tabs");
      s.param("columns", &Options::columns)
          .doc("column names to use instead of the file's header line (which is then skipped)");
      s.param("imu", &Options::imu).doc("6 columns for output imu: gx gy gz (rad/s) ax ay az (m/s^2), body FRD");
      s.param("baro", &Options::baro).doc("1 or 2 columns for output baro: altitude_m [pressure_pa]");
      s.param("gnss", &Options::gnss).doc("3 to 5 columns for output gnss: lat lon alt_m [h_std_m v_std_m]");
      s.param("attitude", &Options::attitude).doc("4 columns for output attitude: qw qx qy qz (q_world_body)");
      s.param("scalar", &Options::scalar).doc("1 column for output scalar");
      s.param("vector", &Options::vector).doc("any number of columns for output vector");
    }
    void validate(std::vector<std::string>& problems) const {
      auto need = [&](const char* port, const std::vector<std::string>& cols, std::size_t lo, std::size_t hi) {
        if (!cols.empty() && (cols.size() < lo || cols.size() > hi))
          problems.push_back(std::string(port) + " takes " + std::to_string(lo) +
                             (lo == hi ? "" : " to " + std::to_string(hi)) + " columns, got " +
                             std::to_string(cols.size()));
      };
      need("imu", imu, 6, 6);
      need("baro", baro, 1, 2);
      need("gnss", gnss, 3, 5);
      need("attitude", attitude, 4, 4);
      need("scalar", scalar, 1, 1);
      if (imu.empty() && baro.empty() && gnss.empty() && attitude.empty() && scalar.empty() && vector.empty())
        problems.push_back("no output has columns: set at least one of imu, baro, gnss, attitude, scalar, vector");
    }
    // The header has every column asked for (the rows are read by the run).
    void check_files(FileProblems& p) const {
      std::vector<std::string> header;
      try {
        header = CsvTable::read_header(path, delimiter == "whitespace" ? ' ' : ',', columns);
      } catch (const Error& e) {
        return p.add("path", e.what());
      }
      auto need = [&](const char* param, const std::vector<std::string>& cols) {
        for (const auto& c : cols)
          if (std::find(header.begin(), header.end(), c) == header.end())
            p.add(param, "no column '" + c + "' in " + path.string() + did_you_mean(c, header) + " (columns: " +
                             join(header, ", ") + ")");
      };
      need("time_column", {time_column});
      need("imu", imu);
      need("baro", baro);
      need("gnss", gnss);
      need("attitude", attitude);
      need("scalar", scalar);
      need("vector", vector);
    }
  };
  static constexpr const char* kType = "csv_log";
  static void declare(ContractBuilder& c) {
    c.doc("reads a timestamped CSV log as typed streams (IMU, baro, GNSS, attitude, scalars)")
        .output<msg::ImuSample>("imu", "from the `imu` columns")
        .output<msg::BaroSample>("baro", "from the `baro` columns")
        .output<msg::GnssFix>("gnss", "from the `gnss` columns")
        .output<msg::Attitude>("attitude", "from the `attitude` columns")
        .output<msg::Scalar>("scalar", "from the `scalar` column")
        .output<msg::Vector>("vector", "from the `vector` columns");
  }

  CsvLog(const Options& o, const NodeContext& ctx) : o_(o), bad_(ctx.bad_input) {}

  void open() override {
    table_ = CsvTable::read(o_.path, o_.delimiter == "whitespace" ? ' ' : ',', o_.columns, /*lenient=*/true);
    report_bad_lines(table_, *bad_);
    time_col_ = table_.require_column(o_.time_column);
    for (const auto* cols : {&o_.imu, &o_.baro, &o_.gnss, &o_.attitude, &o_.scalar, &o_.vector}) {
      std::vector<int> idx;
      for (const auto& c : *cols) idx.push_back(table_.require_column(c));
      columns_.push_back(idx);
    }
    scale_ = o_.time_unit == "ns"       ? 1.0
             : o_.time_unit == "us"     ? 1e3
             : o_.time_unit == "ms"     ? 1e6
             : o_.time_unit == "frames" ? 1e9 / o_.frame_rate_hz
                                        : 1e9;
  }

  // Consecutive rows with one timestamp make one batch (several sensors sampled at once); a
  // batch at or before the previous one, or a port filled twice in one batch, is bad input.
  bool produce(Outputs& out) override {
    while (row_ < table_.rows()) {
      std::string problem;
      const std::optional<Timestamp> t = time_of(row_, problem);
      if (!t) bad_->report(problem.rfind("non-finite", 0) == 0 ? "non-finite value" : "row does not parse",
                           where(row_) + ": " + problem);
      if (!t || !order_.accept(*t, *bad_, where(row_))) {
        ++row_;
        continue;
      }
      bool emitted[kPorts] = {};
      bool any = emit_row(row_++, *t, emitted, out);
      while (row_ < table_.rows()) {  // the rows that follow at the same time join the batch
        const std::optional<Timestamp> u = time_of(row_, problem);
        if (!u || *u != *t) break;  // a bad time is reported by the loop above
        any |= emit_row(row_++, *t, emitted, out);
      }
      if (any) return row_ < table_.rows();
    }
    return false;
  }

 private:
  static constexpr int kPorts = 6;
  static constexpr const char* kPortNames[kPorts] = {"imu", "baro", "gnss", "attitude", "scalar", "vector"};

  std::string where(std::size_t r) const { return table_.name() + ":" + std::to_string(table_.line(r)); }
  // The row's time; nullopt with `problem` when its cell is empty, not a number, or not finite.
  std::optional<Timestamp> time_of(std::size_t r, std::string& problem) const {
    const std::string& cell = table_.cell(r, time_col_);
    if (cell.empty()) {
      problem = "empty time column '" + o_.time_column + "'";
      return std::nullopt;
    }
    char* end = nullptr;
    errno = 0;
    if (scale_ == 1) {  // nanoseconds: exact
      const long long v = std::strtoll(cell.c_str(), &end, 10);
      if (end != cell.c_str() && *end == '\0' && errno == 0) return static_cast<Timestamp>(v);
    }
    const double v = std::strtod(cell.c_str(), &end) * scale_;
    if (end == cell.c_str() || *end != '\0') {
      problem = "time column '" + o_.time_column + "': '" + cell + "' is not a number";
      return std::nullopt;
    }
    if (!std::isfinite(v) || std::abs(v) > 9e18) {
      problem = "non-finite time column '" + o_.time_column + "': '" + cell + "'";
      return std::nullopt;
    }
    return static_cast<Timestamp>(std::llround(v));
  }
  // Emits what row r fills; true when it emitted anything.
  bool emit_row(std::size_t r, Timestamp t, bool (&emitted)[kPorts], Outputs& out) {
    std::vector<double> v;
    bool any = false;
    for (int port = 0; port < kPorts; ++port) {
      if (columns_[port].empty() || !sensor_cells(table_, r, columns_[port], kPortNames[port], *bad_, v)) continue;
      if (emitted[port]) {
        bad_->report("repeated timestamp", where(r) + " (output " + kPortNames[port] + ")");
        continue;
      }
      emitted[port] = any = true;
      switch (port) {
        case 0:
          out.emit("imu", t, msg::ImuSample{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}});
          break;
        case 1:
          out.emit("baro", t, msg::BaroSample{v[0], v.size() > 1 ? v[1] : 0.0});
          break;
        case 2: {
          msg::GnssFix f;
          f.lat_deg = v[0];
          f.lon_deg = v[1];
          f.alt_m = v[2];
          if (v.size() > 3) f.h_std_m = v[3];
          if (v.size() > 4) f.v_std_m = v[4];
          out.emit("gnss", t, f);
          break;
        }
        case 3:
          out.emit("attitude", t, msg::Attitude{Eigen::Quaterniond(v[0], v[1], v[2], v[3]).normalized()});
          break;
        case 4:
          out.emit("scalar", t, msg::Scalar{v[0]});
          break;
        case 5:
          out.emit("vector", t, msg::Vector{v});
          break;
      }
    }
    return any;
  }

  Options o_;
  CsvTable table_;
  int time_col_ = 0;
  double scale_ = 1;
  std::vector<std::vector<int>> columns_;
  std::size_t row_ = 0;
  std::shared_ptr<BadInputLog> bad_;
  TimeOrderCheck order_;
};

}  // namespace

bool sensor_cells(const CsvTable& t, std::size_t r, const std::vector<int>& cols, const std::string& output,
                  BadInputLog& bad, std::vector<double>& v) {
  std::string problem;
  switch (t.numbers(r, cols, v, problem)) {
    case CsvTable::Cells::kOk:
      return true;
    case CsvTable::Cells::kEmpty:
      return false;
    case CsvTable::Cells::kNotANumber:
      bad.report("row does not parse", problem + " (output " + output + ")");
      return false;
    case CsvTable::Cells::kNotFinite:
      bad.report("non-finite value", problem + " (output " + output + ")");
      return false;
  }
  return false;
}

void report_bad_lines(const CsvTable& t, BadInputLog& bad) {
  for (const auto& b : t.bad_lines()) bad.report("row does not parse", t.name() + ":" + std::to_string(b.line) + ": " + b.problem);
}

NodeType csv_log_type() { return make_node_type<CsvLog>(); }

}  // namespace skyfix::io
