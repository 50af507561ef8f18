#include "skyfix/estimators/evaluation/flight_report.h"

#include <fmt/format.h>

#include <cmath>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/dataset.h"

namespace skyfix {
namespace {

using Windows = std::vector<std::pair<double, double>>;

bool inside(const Windows& w, double t) {
  for (const auto& [a, b] : w)
    if (t >= a && t < b) return true;
  return false;
}

ErrorStats stats_of(const TrajectoryMetrics& m, Timestamp start, const std::function<bool(double)>& keep) {
  std::vector<double> e;
  for (std::size_t i = 0; i < m.times.size(); ++i)
    if (keep(ns_to_seconds(m.times[i] - start))) e.push_back(m.errors_m[i]);
  ErrorStats s;
  s.samples = static_cast<int>(e.size());
  s.p50_m = percentile(e, 0.5);
  s.p95_m = percentile(e, 0.95);
  s.max_m = e.empty() ? NAN : *std::max_element(e.begin(), e.end());
  return s;
}

std::string window_text(const Windows& w) {
  std::string s;
  for (const auto& [a, b] : w) s += (s.empty() ? "" : ", ") + fmt::format("{:.0f}-{:.0f} s", a, b);
  return s.empty() ? "none" : s;
}

std::string m_text(double v) { return std::isfinite(v) ? fmt::format("{:.1f} m", v) : "-"; }
std::string num(double v) { return std::isfinite(v) ? fmt::format("{:.4g}", v) : "null"; }

}  // namespace

FlightReport make_flight_report(const FlightReportInputs& in) {
  FlightReport r;
  const DatasetManifest man = read_dataset_manifest(in.dataset);
  for (std::size_t i = 0; i + 1 < man.gnss_outages_s.size(); i += 2)
    r.outages_s.emplace_back(man.gnss_outages_s[i], man.gnss_outages_s[i + 1]);
  for (std::size_t i = 0; i + 3 < man.gnss_spoofs.size(); i += 4)
    r.spoofs_s.emplace_back(man.gnss_spoofs[i], man.gnss_spoofs[i + 1]);
  int zone = 0;
  const auto truth = read_trajectory_csv(man.truth, zone);
  r.utm_zone = zone;
  const Timestamp start = man.start != 0 ? man.start : truth.front().t;
  r.duration_s = ns_to_seconds(truth.back().t - start);
  for (const auto& s : truth) r.truth_en.emplace_back(s.p.x(), s.p.y());

  r.fused = evaluate_trajectory(truth, read_trajectory_csv(in.fused, zone));
  r.fused_en = r.fused.estimate_en;
  r.fused_denied = stats_of(r.fused, start, [&](double t) { return inside(r.outages_s, t) || inside(r.spoofs_s, t); });
  r.fused_spoof = stats_of(r.fused, start, [&](double t) { return inside(r.spoofs_s, t); });

  // When the fusion said GNSS was flagged (its reason column).
  const CsvTable fused = CsvTable::read(in.fused);
  const int tc = fused.require_column("timestamp_ns"), rc = fused.column("reason");
  bool on = false;
  double since = 0, last = 0;
  for (std::size_t i = 0; i < fused.rows() && rc >= 0; ++i) {
    const auto t = fused.integer(i, tc);
    if (!t) continue;
    last = ns_to_seconds(*t - start);
    const bool flagged = fused.cell(i, rc).rfind("GNSS flagged", 0) == 0;
    if (flagged && !on) since = last;
    if (!flagged && on) r.flagged_s.emplace_back(since, last);
    on = flagged;
  }
  if (on) r.flagged_s.emplace_back(since, last);

  if (!in.gnss.empty()) {
    const TrajectoryMetrics g = evaluate_trajectory(truth, read_trajectory_csv(in.gnss, zone));
    r.gnss_en = g.estimate_en;
    for (const Timestamp t : g.times) r.gnss_spoofed.push_back(inside(r.spoofs_s, ns_to_seconds(t - start)) ? 1 : 0);
    r.gnss_spoof = stats_of(g, start, [&](double t) { return inside(r.spoofs_s, t); });
    r.gnss_clean = stats_of(g, start, [&](double t) { return !inside(r.spoofs_s, t) && !inside(r.outages_s, t); });
  }
  if (!in.vgps.empty()) {
    const CsvTable v = CsvTable::read(in.vgps);
    const int sc = v.require_column("status");
    r.vgps_frames = static_cast<int>(v.rows());
    for (std::size_t i = 0; i < v.rows(); ++i) r.vgps_ok += v.cell(i, sc) == "ok" ? 1 : 0;
  }
  return r;
}

std::string to_text(const FlightReport& r) {
  std::string s;
  s += fmt::format("flight {:.0f} s, {:.2f} km; GNSS lost {}; spoofed {}\n", r.duration_s, r.fused.distance_m / 1000,
                   window_text(r.outages_s), window_text(r.spoofs_s));
  s += fmt::format("fused position error     p50 {}  p95 {}  max {}   (whole flight, {} poses)\n",
                   m_text(r.fused.p50_m), m_text(r.fused.p95_m), m_text(r.fused.max_m), r.fused.samples);
  if (r.fused_denied.samples > 0)
    s += fmt::format("  while GNSS lost/spoofed p50 {}  p95 {}  max {}\n", m_text(r.fused_denied.p50_m),
                     m_text(r.fused_denied.p95_m), m_text(r.fused_denied.max_m));
  if (r.gnss_spoof.samples > 0)
    s += fmt::format("GNSS alone while spoofed p50 {}  max {}   (fused: max {})\n", m_text(r.gnss_spoof.p50_m),
                     m_text(r.gnss_spoof.max_m), m_text(r.fused_spoof.max_m));
  std::string flags;
  for (const auto& [a, b] : r.flagged_s) flags += (flags.empty() ? "" : ", ") + fmt::format("{:.1f}-{:.1f} s", a, b);
  s += "GNSS flagged as spoofed: " + (flags.empty() ? std::string("never") : flags) + "\n";
  if (r.vgps_frames > 0)
    s += fmt::format("visual GPS localized {} of {} frames ({:.0f} %)\n", r.vgps_ok, r.vgps_frames,
                     100.0 * r.vgps_ok / r.vgps_frames);
  return s;
}

std::string to_json(const FlightReport& r) {
  auto win = [](const Windows& w) {
    std::string s = "[";
    for (const auto& [a, b] : w) s += (s.size() > 1 ? "," : "") + fmt::format("[{},{}]", num(a), num(b));
    return s + "]";
  };
  auto st = [](const ErrorStats& e) {
    return fmt::format("{{\"samples\":{},\"p50_m\":{},\"p95_m\":{},\"max_m\":{}}}", e.samples, num(e.p50_m),
                       num(e.p95_m), num(e.max_m));
  };
  return fmt::format(
      "{{\"duration_s\":{},\"distance_m\":{},\"outages_s\":{},\"spoofs_s\":{},\"fused\":{{\"samples\":{},\"ate_rmse_"
      "m\":{},"
      "\"p50_m\":{},\"p95_m\":{},\"max_m\":{}}},\"fused_denied\":{},\"fused_spoof\":{},\"gnss_spoof\":{},"
      "\"gnss_clean\":{},\"gnss_flagged_s\":{},\"vgps_frames\":{},\"vgps_ok\":{}}}\n",
      num(r.duration_s), num(r.fused.distance_m), win(r.outages_s), win(r.spoofs_s), r.fused.samples,
      num(r.fused.ate_rmse_m), num(r.fused.p50_m), num(r.fused.p95_m), num(r.fused.max_m), st(r.fused_denied),
      st(r.fused_spoof), st(r.gnss_spoof), st(r.gnss_clean), win(r.flagged_s), r.vgps_frames, r.vgps_ok);
}

cv::Mat plot_flight(const FlightReport& r, const GeoRaster* map, int size_px) {
  const cv::Scalar green(0, 160, 0), orange(0, 140, 255), red(0, 0, 230), blue(220, 80, 0);
  std::vector<PlotTrack> tracks{{r.truth_en, green, 5}};
  // GNSS: orange, its spoofed stretches red (a gap where it was lost).
  if (!r.gnss_en.empty()) tracks.push_back({r.gnss_en, orange, 2});
  for (std::size_t i = 0; i < r.gnss_en.size(); ++i) {  // each spoofed stretch again, in red
    if (i >= r.gnss_spoofed.size() || !r.gnss_spoofed[i]) continue;
    if (i == 0 || !r.gnss_spoofed[i - 1]) tracks.push_back({{}, red, 3});
    tracks.back().en.push_back(r.gnss_en[i]);
  }
  tracks.push_back({r.fused_en, blue, 2});
  std::vector<PlotLegend> legend{{"truth", green, true},
                                 {"GNSS (a straight jump where it was lost)", orange, true},
                                 {"GNSS while spoofed", red, true},
                                 {"skyfix fused (visual GPS + odometry + GNSS)", blue, true},
                                 {fmt::format("fused error p50 {} p95 {} max {}", m_text(r.fused.p50_m),
                                              m_text(r.fused.p95_m), m_text(r.fused.max_m)),
                                  blue, false}};
  if (r.gnss_spoof.samples > 0)
    legend.push_back({fmt::format("GNSS alone while spoofed: max {}", m_text(r.gnss_spoof.max_m)), red, false});
  return plot_tracks(tracks, legend, map, size_px);
}

}  // namespace skyfix
