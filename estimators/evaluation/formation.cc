#include "skyfix/estimators/evaluation/formation.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/estimators/evaluation/trajectory.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/map/geo_raster.h"

namespace skyfix {
namespace {

// The sample of `track` at t, interpolated (headings along the shorter arc); false outside it.
bool sample_at(const std::vector<AgentSample>& track, Timestamp t, AgentSample& out) {
  if (track.empty() || t < track.front().t || t > track.back().t) return false;
  auto it = std::lower_bound(track.begin(), track.end(), t, [](const AgentSample& s, Timestamp v) { return s.t < v; });
  if (it->t == t || it == track.begin()) {
    out = *it;
    return true;
  }
  const AgentSample& b = *it;
  const AgentSample& a = *(it - 1);
  const double u = double(t - a.t) / double(b.t - a.t);
  out.t = t;
  out.en = a.en + u * (b.en - a.en);
  const double dh = std::remainder(b.heading_deg - a.heading_deg, 360.0);
  out.heading_deg = a.heading_deg + u * dh;
  out.pitch_deg = a.pitch_deg + u * (b.pitch_deg - a.pitch_deg);
  out.roll_deg = a.roll_deg + u * (b.roll_deg - a.roll_deg);
  return true;
}

// The nearest-rank quantile (trajectory.h's percentile() interpolates).
double nearest_rank_percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

double rms(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / double(v.size()));
}

OwnFixError fix_errors(const AgentTracks& a, Timestamp from) {
  std::vector<double> e, tilt;
  for (const auto& s : a.estimate) {
    AgentSample t;
    if (s.t < from || !sample_at(a.truth, s.t, t)) continue;
    e.push_back((s.en - t.en).norm());
    const double d = std::hypot(s.pitch_deg - t.pitch_deg, s.roll_deg - t.roll_deg);
    if (std::isfinite(d)) tilt.push_back(d);
  }
  OwnFixError r;
  r.p50_m = nearest_rank_percentile(e, 0.5), r.p90_m = nearest_rank_percentile(e, 0.9);
  r.tilt_p50_deg = nearest_rank_percentile(tilt, 0.5), r.tilt_p90_deg = nearest_rank_percentile(tilt, 0.9);
  return r;
}

std::string json_number(double v) { return std::isfinite(v) ? fmt::format("{:.3f}", v) : "null"; }

}  // namespace

std::vector<AgentSample> read_agent_track(const std::filesystem::path& file) {
  const CsvTable t = CsvTable::read(file);
  const int ct = t.require_column("timestamp_ns"), ce = t.require_column("east_m"), cn = t.require_column("north_m");
  const int ch = t.column("heading_deg"), cs = t.column("status");
  const int cp = t.column("pitch_deg"), cr = t.column("roll_deg");
  std::vector<AgentSample> out;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    if (cs >= 0 && t.cell(r, cs) != "ok") continue;
    const auto ts = t.number(r, ct), e = t.number(r, ce), n = t.number(r, cn);
    if (!ts || !e || !n) continue;
    AgentSample s;
    s.t = static_cast<Timestamp>(*ts);
    s.en = Eigen::Vector2d(*e, *n);
    if (ch >= 0)
      if (const auto h = t.number(r, ch)) s.heading_deg = *h;
    if (cp >= 0 && cr >= 0)
      if (const auto p = t.number(r, cp), q = t.number(r, cr); p && q) s.pitch_deg = *p, s.roll_deg = *q;
    if (!out.empty() && s.t <= out.back().t) continue;
    out.push_back(s);
  }
  return out;
}

FormationReport evaluate_formation(const AgentTracks& leader, const std::vector<AgentTracks>& followers,
                                   Timestamp from) {
  FormationReport r;
  r.from = from;
  r.leader_fix = fix_errors(leader, from);
  r.min_separation_m = INFINITY;
  auto separation = [&](double d, const std::string& a, const std::string& b) {
    if (d < r.min_separation_m) {
      r.min_separation_m = d;
      r.min_separation_between = a + " and " + b;
    }
  };
  for (std::size_t i = 0; i < followers.size(); ++i) {
    const AgentTracks& f = followers[i];
    FollowerFormation m;
    m.name = f.name;
    std::vector<double> dist, slot;
    for (const auto& s : f.truth) {
      AgentSample l;
      if (s.t < from || !sample_at(leader.truth, s.t, l) || !std::isfinite(l.heading_deg)) continue;
      const Eigen::Vector2d offset = formation_offset(f.slot, l.heading_deg);
      const double sep = (s.en - l.en).norm();
      dist.push_back(std::abs(sep - offset.norm()));
      slot.push_back((s.en - (l.en + offset)).norm());
      separation(sep, f.name, leader.name);
      for (std::size_t j = i + 1; j < followers.size(); ++j) {
        AgentSample o;
        if (sample_at(followers[j].truth, s.t, o)) separation((s.en - o.en).norm(), f.name, followers[j].name);
      }
    }
    m.samples = static_cast<int>(dist.size());
    m.distance_rms_m = rms(dist);
    m.distance_max_m = dist.empty() ? NAN : *std::max_element(dist.begin(), dist.end());
    m.slot_rms_m = rms(slot);
    m.slot_p50_m = nearest_rank_percentile(slot, 0.5);
    m.slot_max_m = slot.empty() ? NAN : *std::max_element(slot.begin(), slot.end());
    m.fix = fix_errors(f, from);
    r.followers.push_back(m);
  }
  if (!std::isfinite(r.min_separation_m)) r.min_separation_m = NAN;
  return r;
}

std::string OwnFixError::json() const {
  return fmt::format("\"fix_p50_m\": {}, \"fix_p90_m\": {}, \"tilt_p50_deg\": {}, \"tilt_p90_deg\": {}",
                     json_number(p50_m), json_number(p90_m), json_number(tilt_p50_deg), json_number(tilt_p90_deg));
}

std::string OwnFixError::text() const {
  std::string o = fmt::format("own fix error p50 {:.2f} m, p90 {:.2f} m", p50_m, p90_m);
  if (std::isfinite(tilt_p50_deg))
    o += fmt::format("; pitch/roll error p50 {:.2f} deg, p90 {:.2f} deg", tilt_p50_deg, tilt_p90_deg);
  return o;
}

std::string FormationReport::to_json() const {
  std::string o = "{\n  \"leader\": {" + leader_fix.json() + "},\n";
  o += "  \"min_separation_m\": " + json_number(min_separation_m) + ",\n  \"min_separation_between\": \"" +
       min_separation_between + "\",\n  \"followers\": [";
  for (std::size_t i = 0; i < followers.size(); ++i) {
    const auto& f = followers[i];
    o += fmt::format(
        "{}\n    {{\"name\": \"{}\", \"samples\": {}, \"distance_error_rms_m\": {}, \"distance_error_max_m\": {}, "
        "\"slot_error_rms_m\": {}, \"slot_error_p50_m\": {}, \"slot_error_max_m\": {}, {}}}",
        i ? "," : "", f.name, f.samples, json_number(f.distance_rms_m), json_number(f.distance_max_m),
        json_number(f.slot_rms_m), json_number(f.slot_p50_m), json_number(f.slot_max_m), f.fix.json());
  }
  return o + "\n  ]\n}\n";
}

std::string FormationReport::to_text() const {
  std::string o = "leader: " + leader_fix.text() + "\n";
  for (const auto& f : followers)
    o += fmt::format(
        "{}: formation distance error RMS {:.2f} m (max {:.2f}); slot error RMS {:.2f} m (p50 {:.2f}, max {:.2f}); "
        "{}\n",
        f.name, f.distance_rms_m, f.distance_max_m, f.slot_rms_m, f.slot_p50_m, f.slot_max_m, f.fix.text());
  o += fmt::format("minimum separation {:.2f} m ({})\n", min_separation_m, min_separation_between);
  return o;
}

cv::Mat plot_formation(const AgentTracks& leader, const std::vector<AgentTracks>& followers,
                       const FormationReport& report, const GeoRaster* map, int size_px) {
  std::vector<const AgentTracks*> all{&leader};
  for (const auto& f : followers) all.push_back(&f);
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  for (const auto* a : all)
    for (const auto* v : {&a->truth, &a->estimate})
      for (const auto& s : *v) lo = lo.cwiseMin(s.en), hi = hi.cwiseMax(s.en);
  if (lo.x() > hi.x()) throw Error("plot_formation: no samples");
  const PlotFrame f = plot_frame(lo, hi, std::max(3.0, 0.06 * (hi - lo).maxCoeff()), size_px);
  const cv::Size size = f.size;
  auto to_px = [&](const Eigen::Vector2d& p) { return f.to_px(p); };
  cv::Mat img = plot_canvas(f, map, 0.45, 140);
  const cv::Scalar colours[] = {{30, 30, 200}, {200, 90, 20}, {20, 150, 20}, {160, 40, 160}, {0, 140, 200}};
  const double fs = std::clamp(size.width / 900.0, 0.4, 0.8);
  const int lh = static_cast<int>(36 * fs);
  for (std::size_t i = 0; i < all.size(); ++i) {
    const cv::Scalar c = colours[i % 5];
    auto line = [&](const std::vector<AgentSample>& v, int w) {
      std::vector<cv::Point> pts;
      for (const auto& s : v) pts.push_back(to_px(s.en));
      if (pts.size() > 1) cv::polylines(img, pts, false, c, w, cv::LINE_AA);
    };
    line(all[i]->truth, 3);
    line(all[i]->estimate, 1);
    if (!all[i]->truth.empty()) cv::circle(img, to_px(all[i]->truth.front().en), 6, c, 2, cv::LINE_AA);
    std::string label = all[i]->name;
    if (i > 0 && i - 1 < report.followers.size())
      label += fmt::format(": distance error RMS {:.2f} m", report.followers[i - 1].distance_rms_m);
    cv::putText(img, label, {10, int(i + 1) * lh}, cv::FONT_HERSHEY_SIMPLEX, fs, c, 2, cv::LINE_AA);
  }
  cv::putText(img, "thick: truth, thin: own visual fixes, circle: start", {10, int(all.size() + 1) * lh},
              cv::FONT_HERSHEY_SIMPLEX, fs * 0.8, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  draw_scale_bar(img, f);
  return img;
}

}  // namespace skyfix
