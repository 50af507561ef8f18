#include "skyfix/estimators/evaluation/trajectory.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix {

std::vector<TrajectorySample> read_trajectory_csv(const std::filesystem::path& file, int& zone) {
  const CsvTable t = CsvTable::read(file);
  const int ct = t.require_column("timestamp_ns");
  const int lat = t.column("lat") >= 0 ? t.column("lat") : t.column("lat_deg");
  const int lon = t.column("lon") >= 0 ? t.column("lon") : t.column("lon_deg");
  const int x = t.column("x_m"), y = t.column("y_m");
  const bool local = (lat < 0 || lon < 0) && x >= 0 && y >= 0;
  if ((lat < 0 || lon < 0) && !local)
    throw Error(file.string() +
                ": needs lat and lon columns (csv_sink of a PoseEstimate, or a dataset's truth.csv), or x_m and y_m "
                "(csv_sink of a Track3D)");
  if (zone != 0 && (zone == kLocalFrame) != local)
    throw Error(file.string() + (local ? ": x_m, y_m in a local frame, the other trajectory lat, lon"
                                       : ": lat, lon, the other trajectory x_m, y_m in a local frame") +
                "; both must be in one frame");
  if (local) zone = kLocalFrame;
  const int alt = local ? t.column("z_m") : t.column("alt_m"), status = t.column("status");
  const int sigma_up = t.column("std_up_m");
  std::vector<TrajectorySample> out;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const std::string& st = status >= 0 ? t.cell(r, status) : std::string();
    if (status >= 0 && st != "ok" && !(local && (st == "measured" || st.empty()))) continue;
    const auto a = t.number(r, local ? x : lat), b = t.number(r, local ? y : lon);
    const auto ts = t.integer(r, ct);
    if (!a || !b || !ts || !std::isfinite(*a) || !std::isfinite(*b)) continue;
    const double h = alt >= 0 ? t.number(r, alt).value_or(NAN) : NAN;
    const double su = sigma_up >= 0 ? t.number(r, sigma_up).value_or(NAN) : NAN;
    if (local) {
      out.push_back({*ts, {*a, *b, h}, su});
      continue;
    }
    if (zone == 0) zone = geo::to_utm({*a, *b}).zone;
    const geo::UtmCoord u = geo::to_utm({*a, *b}, zone);
    out.push_back({*ts, {u.easting_m, u.northing_m, h}, su});
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& x, const auto& y) { return x.t < y.t; });
  if (out.empty()) throw Error(file.string() + ": no rows with a position");
  return out;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

namespace {

std::string num(double v) { return std::isfinite(v) ? fmt::format("{:.4g}", v) : "null"; }

}  // namespace

TrajectoryMetrics evaluate_trajectory(const std::vector<TrajectorySample>& truth,
                                      const std::vector<TrajectorySample>& est, double segment_m,
                                      double min_drift_distance_m) {
  TrajectoryMetrics m;
  m.segment_m = segment_m;
  if (truth.size() < 2) throw Error("eval: the truth needs at least two samples");
  // Truth path length at each truth sample.
  std::vector<double> dist(truth.size(), 0);
  for (std::size_t i = 1; i < truth.size(); ++i)
    dist[i] = dist[i - 1] + (truth[i].p.head<2>() - truth[i - 1].p.head<2>()).norm();
  std::vector<Eigen::Vector2d> err;
  std::vector<double> vert;
  int within = 0;
  std::size_t k = 0;
  Timestamp t_first = 0, t_last = 0;
  for (const auto& e : est) {
    if (e.t < truth.front().t || e.t > truth.back().t) {
      ++m.skipped;
      continue;
    }
    while (k + 1 < truth.size() && truth[k + 1].t < e.t) ++k;
    const std::size_t j = std::min(k + 1, truth.size() - 1);
    const double span = double(truth[j].t - truth[k].t);
    const double a = span > 0 ? double(e.t - truth[k].t) / span : 0;
    const Eigen::Vector3d p = truth[k].p + a * (truth[j].p - truth[k].p);
    if (m.truth_en.empty()) t_first = e.t;
    t_last = e.t;
    m.times.push_back(e.t);
    m.truth_en.push_back(p.head<2>());
    m.estimate_en.push_back(e.p.head<2>());
    m.distances_m.push_back(dist[k] + a * (dist[j] - dist[k]));
    err.push_back(e.p.head<2>() - p.head<2>());
    m.errors_m.push_back(err.back().norm());
    if (std::isfinite(e.p.z()) && std::isfinite(p.z())) {
      vert.push_back(e.p.z() - p.z());
      if (std::isfinite(e.sigma_up_m)) {
        ++m.vertical_sigma_samples;
        within += std::abs(vert.back()) <= 3 * e.sigma_up_m ? 1 : 0;
      }
    }
  }
  if (m.vertical_sigma_samples) m.vertical_within_3sigma = double(within) / m.vertical_sigma_samples;
  m.samples = static_cast<int>(err.size());
  if (m.samples == 0) throw Error("eval: no estimate falls inside the truth's time span");
  double s2 = 0;
  for (double e : m.errors_m) s2 += e * e;
  m.ate_rmse_m = std::sqrt(s2 / m.samples);
  if (!vert.empty()) {
    double v2 = 0;
    for (double v : vert) v2 += v * v;
    m.vertical_rmse_m = std::sqrt(v2 / vert.size());
  }
  m.p50_m = percentile(m.errors_m, 0.5);
  m.p90_m = percentile(m.errors_m, 0.9);
  m.p95_m = percentile(m.errors_m, 0.95);
  m.p99_m = percentile(m.errors_m, 0.99);
  m.max_m = *std::max_element(m.errors_m.begin(), m.errors_m.end());
  m.final_error_m = m.errors_m.back();
  m.distance_m = m.distances_m.back() - m.distances_m.front();
  m.duration_s = (t_last - t_first) * 1e-9;
  if (m.distance_m > 0) m.drift_pct = 100 * (err.back() - err.front()).norm() / m.distance_m;
  for (int i = 0; i < m.samples; ++i) {
    const double d = m.distances_m[i] - m.distances_m.front();
    if (d >= min_drift_distance_m) {
      const double pct = 100 * (err[i] - err.front()).norm() / d;
      m.max_drift_pct = std::isfinite(m.max_drift_pct) ? std::max(m.max_drift_pct, pct) : pct;
    }
  }
  // RPE over path segments.
  double r2 = 0, pct = 0;
  std::size_t j = 0;
  for (int i = 0; i < m.samples; ++i) {
    j = std::max<std::size_t>(j, i);
    while (j < m.distances_m.size() && m.distances_m[j] - m.distances_m[i] < segment_m) ++j;
    if (j >= m.distances_m.size()) break;
    const Eigen::Vector2d de = (m.estimate_en[j] - m.estimate_en[i]) - (m.truth_en[j] - m.truth_en[i]);
    r2 += de.squaredNorm();
    pct += 100 * de.norm() / (m.distances_m[j] - m.distances_m[i]);
    ++m.rpe_segments;
  }
  if (m.rpe_segments) {
    m.rpe_rmse_m = std::sqrt(r2 / m.rpe_segments);
    m.rpe_mean_pct = pct / m.rpe_segments;
  }
  return m;
}

std::string to_json(const TrajectoryMetrics& m) {
  return fmt::format(
      "{{\n  \"samples\": {}, \"skipped\": {}, \"duration_s\": {}, \"distance_m\": {},\n"
      "  \"ate_rmse_m\": {}, \"vertical_rmse_m\": {}, \"vertical_within_3sigma\": {},\n"
      "  \"error_m\": {{\"p50\": {}, \"p90\": {}, \"p95\": {}, \"p99\": {}, \"max\": {}, \"final\": {}}},\n"
      "  \"drift_pct\": {}, \"max_drift_pct\": {},\n"
      "  \"rpe\": {{\"segment_m\": {}, \"segments\": {}, \"rmse_m\": {}, \"mean_pct\": {}}}\n}}\n",
      m.samples, m.skipped, num(m.duration_s), num(m.distance_m), num(m.ate_rmse_m), num(m.vertical_rmse_m),
      num(m.vertical_within_3sigma), num(m.p50_m), num(m.p90_m), num(m.p95_m), num(m.p99_m), num(m.max_m), num(m.final_error_m), num(m.drift_pct),
      num(m.max_drift_pct), num(m.segment_m), m.rpe_segments, num(m.rpe_rmse_m), num(m.rpe_mean_pct));
}

void write_errors_csv(const TrajectoryMetrics& m, const std::filesystem::path& file) {
  std::ofstream f(file);
  if (!f) throw Error("cannot write " + file.string());
  f << "timestamp_ns,distance_m,error_east_m,error_north_m,error_m\n";
  for (std::size_t i = 0; i < m.times.size(); ++i) {
    const Eigen::Vector2d e = m.estimate_en[i] - m.truth_en[i];
    f << m.times[i] << ',' << fmt::format("{:.3f},{:.4f},{:.4f},{:.4f}\n", m.distances_m[i], e.x(), e.y(), m.errors_m[i]);
  }
}

std::string to_text(const TrajectoryMetrics& m) {
  return fmt::format(
      "samples      {} ({} outside the truth's time span)\n"
      "travelled    {:.1f} m in {:.1f} s\n"
      "ATE RMSE     {:.3f} m horizontal, {:.3f} m vertical{}\n"
      "error        p50 {:.3f}  p90 {:.3f}  p95 {:.3f}  p99 {:.3f}  max {:.3f}  final {:.3f} m\n"
      "drift        {:.3f} % of distance (max {:.3f} %)\n"
      "RPE {:.0f} m    {:.3f} m RMSE, {:.3f} % mean ({} segments)\n",
      m.samples, m.skipped, m.distance_m, m.duration_s, m.ate_rmse_m, m.vertical_rmse_m,
      m.vertical_sigma_samples ? fmt::format(" ({:.1f}% within its 3-sigma)", 100 * m.vertical_within_3sigma) : "",
      m.p50_m, m.p90_m, m.p95_m,
      m.p99_m, m.max_m, m.final_error_m, m.drift_pct, m.max_drift_pct, m.segment_m, m.rpe_rmse_m, m.rpe_mean_pct,
      m.rpe_segments);
}

PlotFrame plot_frame(Eigen::Vector2d lo, Eigen::Vector2d hi, double margin_m, int size_px) {
  PlotFrame f;
  lo.array() -= margin_m;
  hi.array() += margin_m;
  f.lo = lo, f.hi = hi;
  f.scale = size_px / std::max(1.0, (hi - lo).maxCoeff());  // px per metre
  f.size = cv::Size(std::max(64, int((hi.x() - lo.x()) * f.scale)), std::max(64, int((hi.y() - lo.y()) * f.scale)));
  return f;
}

cv::Mat plot_canvas(const PlotFrame& f, const GeoRaster* map, double keep, double add) {
  cv::Mat img(f.size, CV_8UC3, cv::Scalar(255, 255, 255));
  if (!map) return img;
  // Resample the map into the plot frame (a picture, not a product).
  cv::Mat mx(f.size, CV_32F), my(f.size, CV_32F);
  for (int y = 0; y < f.size.height; ++y)
    for (int x = 0; x < f.size.width; ++x) {
      const Eigen::Vector2d px = map->crs_to_pixel({f.lo.x() + x / f.scale, f.hi.y() - y / f.scale});
      mx.at<float>(y, x) = static_cast<float>(px.x());
      my.at<float>(y, x) = static_cast<float>(px.y());
    }
  cv::Mat src = map->image();
  if (src.channels() == 1) cv::cvtColor(src, src, cv::COLOR_GRAY2BGR);
  if (src.depth() != CV_8U) src.convertTo(src, CV_8U);
  cv::remap(src, img, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(255, 255, 255));
  return img * keep + cv::Scalar(add, add, add);
}

void draw_scale_bar(cv::Mat& img, const PlotFrame& f) {
  const double bar = std::pow(10, std::floor(std::log10((f.hi.x() - f.lo.x()) / 4)));
  const cv::Point b0(20, f.size.height - 20), b1(20 + int(bar * f.scale), f.size.height - 20);
  cv::line(img, b0, b1, cv::Scalar(0, 0, 0), 3);
  cv::putText(img, fmt::format("{:.0f} m", bar), b0 + cv::Point(0, -8), cv::FONT_HERSHEY_SIMPLEX, 0.6,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

cv::Mat plot_tracks(const std::vector<PlotTrack>& tracks, const std::vector<PlotLegend>& legend, const GeoRaster* map,
                    int size_px) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  for (const auto& t : tracks)
    for (const auto& p : t.en) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  if (lo.x() > hi.x()) lo = hi = Eigen::Vector2d::Zero();
  // 5 % on each side; at least 20 m for a flight, less for a small one (a cage: half its size).
  const double extent = (hi - lo).maxCoeff();
  const PlotFrame f = plot_frame(lo, hi, std::max(0.05 * extent, std::min(20.0, 0.5 * extent + 0.5)), size_px);
  const cv::Size size = f.size;
  auto to_px = [&](const Eigen::Vector2d& p) { return f.to_px(p); };
  cv::Mat img = plot_canvas(f, map, 0.6, 102);  // lightened under the lines
  for (const auto& t : tracks) {
    std::vector<cv::Point> pts;
    for (const auto& p : t.en) pts.push_back(to_px(p));
    if (pts.size() > 1) cv::polylines(img, pts, false, t.color, t.width, cv::LINE_AA);
  }
  // Legend and scale bar.
  draw_scale_bar(img, f);
  const double fs = std::clamp(size.width / 700.0, 0.35, 0.7);
  const int lh = static_cast<int>(40 * fs);
  if (map && !legend.empty()) {  // a pale box under the legend, so that it reads over the map
    int w = 0;
    for (const auto& l : legend) {
      int base = 0;
      w = std::max(w, cv::getTextSize(l.text, cv::FONT_HERSHEY_SIMPLEX, fs, 2, &base).width);
    }
    const cv::Rect box(0, 0, std::min(size.width, w + 20), std::min(size.height, int(legend.size()) * lh + lh / 2));
    cv::Mat roi = img(box);
    roi = roi * 0.3 + cv::Scalar(178, 178, 178);
  }
  int row = 1;
  for (const auto& l : legend)
    cv::putText(img, l.text, {10, row++ * lh}, cv::FONT_HERSHEY_SIMPLEX, fs, l.color, l.bold ? 2 : 1, cv::LINE_AA);
  return img;
}

cv::Mat plot_trajectory(const TrajectoryMetrics& m, const GeoRaster* map, int size_px) {
  const cv::Scalar green(0, 160, 0), red(0, 0, 220);
  return plot_tracks({{m.truth_en, green, 3}, {m.estimate_en, red, 2}},
                     {{"truth", green, true},
                      {"estimate", red, true},
                      {fmt::format("ATE {:.2f} m, max {:.2f} m", m.ate_rmse_m, m.max_m), red, false},
                      {fmt::format("drift {:.2f} %", m.drift_pct), red, false}},
                     map, size_px);
}

}  // namespace skyfix
