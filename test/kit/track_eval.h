// A track (csv_sink of Track3D: timestamp_ns, x_m, y_m, z_m, ..., status) against the truth
// (the same columns, cage_sim's `truth`), interpolated at each row's time: the ground stereo
// tracker's pipeline tests.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "skyfix/sensors/io/csv.h"

namespace skyfix::testing {

struct TrackRow {
  double t_s = 0;
  std::string status;
  Eigen::Vector3d p = Eigen::Vector3d::Constant(NAN);
  double error_m = NAN;  // NaN without a position
  double sigma_m = NAN;  // the root of the covariance's trace (std_x_m, std_y_m, std_z_m)
};

struct TrackErrors {
  std::vector<TrackRow> rows;
  std::map<std::string, std::vector<double>> by_status;  // errors (m) of the rows with a position
  double rmse(const std::string& status) const {
    const auto it = by_status.find(status);
    if (it == by_status.end() || it->second.empty()) return NAN;
    double s = 0;
    for (double e : it->second) s += e * e;
    return std::sqrt(s / static_cast<double>(it->second.size()));
  }
  double max(const std::string& status) const {
    const auto it = by_status.find(status);
    return it == by_status.end() || it->second.empty() ? NAN : *std::max_element(it->second.begin(), it->second.end());
  }
  int count(const std::string& status) const {
    int n = 0;
    for (const auto& r : rows) n += r.status == status;
    return n;
  }
};

inline TrackErrors track_errors(const std::filesystem::path& track_csv, const std::filesystem::path& truth_csv) {
  auto read = [](const std::filesystem::path& f) {
    std::vector<TrackRow> out;
    const CsvTable t = CsvTable::read(f);
    const int tc = t.require_column("timestamp_ns"), x = t.require_column("x_m"), y = t.require_column("y_m"),
              z = t.require_column("z_m"), s = t.require_column("status");
    const int sx = t.column("std_x_m"), sy = t.column("std_y_m"), sz = t.column("std_z_m");
    for (std::size_t r = 0; r < t.rows(); ++r) {
      TrackRow row;
      row.t_s = static_cast<double>(*t.integer(r, tc)) * 1e-9;
      row.status = t.cell(r, s);
      if (const auto v = t.number(r, x)) row.p = Eigen::Vector3d(*v, *t.number(r, y), *t.number(r, z));
      if (sx >= 0 && t.number(r, sx))
        row.sigma_m =
            std::sqrt(std::pow(*t.number(r, sx), 2) + std::pow(*t.number(r, sy), 2) + std::pow(*t.number(r, sz), 2));
      out.push_back(row);
    }
    return out;
  };
  const std::vector<TrackRow> truth = read(truth_csv);
  TrackErrors e;
  e.rows = read(track_csv);
  for (auto& r : e.rows) {
    if (!std::isfinite(r.p.x())) continue;
    const auto it =
        std::lower_bound(truth.begin(), truth.end(), r.t_s, [](const TrackRow& a, double t) { return a.t_s < t; });
    if (it == truth.begin() || it == truth.end()) continue;
    const TrackRow &b = *it, &a = *(it - 1);
    const Eigen::Vector3d q = a.p + (r.t_s - a.t_s) / (b.t_s - a.t_s) * (b.p - a.p);
    r.error_m = (r.p - q).norm();
    e.by_status[r.status].push_back(r.error_m);
  }
  return e;
}

}  // namespace skyfix::testing
