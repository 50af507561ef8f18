#include "skyfix/sensors/gnss/gnss_track.h"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/core/msg/message.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/dataflash.h"
#include "skyfix/sensors/io/image_folder.h"
#include "skyfix/sensors/io/nmea.h"
#include "skyfix/sensors/io/track_files.h"
#include "skyfix/sensors/io/ulog.h"

namespace skyfix {
namespace fs = std::filesystem;
namespace {

// The column named `chosen`, or the first header among `candidates` (case-insensitive); -1.
int find_column(const CsvTable& t, const std::string& chosen, const std::vector<std::string>& candidates) {
  return chosen.empty() ? t.column_of_any(candidates) : t.require_column(chosen);
}

int need_column(const CsvTable& t, const std::string& chosen, const std::vector<std::string>& candidates,
                const std::string& what) {
  const int c = find_column(t, chosen, candidates);
  if (c < 0)
    throw Error(t.name() + ": no " + what + " column: none of " + join(candidates, ", ") + " among the header's " +
                join(t.header(), ", ") + "; name it with the track's column option");
  return c;
}

// Gives each sample the attitude of the nearest of `n` attitude records, when one is within
// 0.1 s: sample_us(k) and record_us(j) on one clock, records in time order; q(j) the record's.
template <class SampleUs, class RecordUs, class Q>
void attach_nearest_attitude(GnssTrack& track, std::size_t n, SampleUs sample_us, RecordUs record_us, Q q) {
  if (n == 0) return;
  std::size_t j = 0;
  for (std::size_t k = 0; k < track.samples.size(); ++k) {
    const double us = sample_us(k);
    while (j + 1 < n && std::fabs(record_us(j + 1) - us) <= std::fabs(record_us(j) - us)) ++j;
    if (std::fabs(record_us(j) - us) < 1e5) track.samples[k].q_world_body = q(j);
  }
}

// Sorts by time; a repeated time keeps the first sample; descending order is an error.
GnssTrack finish(GnssTrack track, const std::vector<int>& lines) {
  std::vector<TrackSample> out;
  for (std::size_t i = 0; i < track.samples.size(); ++i) {
    if (!out.empty() && track.samples[i].t_ns < out.back().t_ns)
      throw Error(track.source + (lines.empty() ? "" : ":" + std::to_string(lines[i])) + ": time goes backwards (" +
                  iso8601_utc(track.samples[i].t_ns) + " after " + iso8601_utc(out.back().t_ns) +
                  "); sort the track by time");
    if (!out.empty() && track.samples[i].t_ns == out.back().t_ns) continue;
    out.push_back(track.samples[i]);
  }
  if (out.size() < 2)
    throw Error(track.source + ": a track needs at least two samples with a time and a position, this one has " +
                std::to_string(out.size()));
  track.samples = std::move(out);
  return track;
}

}  // namespace

std::optional<Timestamp> parse_time_cell(const std::string& raw) {
  const std::string cell = trim(raw);
  if (cell.empty()) return std::nullopt;
  if (auto t = parse_iso8601_utc(cell)) return t;
  if (auto t = parse_exif_datetime(cell)) return t;
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (end == cell.c_str() || *end != '\0' || !std::isfinite(v)) return std::nullopt;
  if (std::fabs(v) < 1e12) return seconds_to_ns(v);  // seconds since the epoch
  const bool integral = cell.find_first_of(".eE") == std::string::npos;
  return integral ? static_cast<Timestamp>(std::stoll(cell)) : static_cast<Timestamp>(std::llround(v));
}

const std::vector<std::string>& time_column_names() {
  static const std::vector<std::string> names = {"timestamp_ns", "t_ns", "time_ns",   "utctime",
                                                 "time_utc",     "time", "timestamp", "datetime"};
  return names;
}

GnssTrack read_csv_track(const fs::path& file, const TrackCsvColumns& cols) {
  const CsvTable t = CsvTable::read(file);
  const int ct = need_column(t, cols.time, time_column_names(), "time");
  const int clat = need_column(t, cols.lat, {"lat", "latitude", "gpslatitude", "lat_deg"}, "latitude");
  const int clon = need_column(t, cols.lon, {"lon", "lng", "longitude", "gpslongitude", "lon_deg"}, "longitude");
  const int calt = find_column(t, cols.alt, {"alt_m", "alt", "altitude", "altitudewgs84", "gpsaltitude", "height_m"});
  const int cve = find_column(t, "", {"vel_e", "ve", "vel_east"}),
            cvn = find_column(t, "", {"vel_n", "vn", "vel_north"}), cvu = find_column(t, "", {"vel_u", "vu", "vel_up"});
  const int cy = find_column(t, "", {"yaw_deg", "heading", "yaw"}),
            cp = find_column(t, "", {"pitch_deg", "pitchangle", "pitch"}),
            cr = find_column(t, "", {"roll_deg", "rollangle", "roll"});
  const int cqw = find_column(t, "", {"qw"}), cqx = find_column(t, "", {"qx"}), cqy = find_column(t, "", {"qy"}),
            cqz = find_column(t, "", {"qz"});
  GnssTrack track;
  track.source = file.string();
  std::vector<int> lines;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const auto time = parse_time_cell(t.cell(r, ct));
    if (!time)
      throw Error(t.name() + ":" + std::to_string(t.line(r)) + ": column '" + t.header()[ct] + "': '" + t.cell(r, ct) +
                  "' is not a time (integer ns, seconds since the epoch, ISO 8601 UTC or YYYY:MM:DD HH:MM:SS)");
    const auto lat = t.number(r, clat), lon = t.number(r, clon);
    if (!lat || !lon) continue;  // a row without a fix
    TrackSample s;
    s.t_ns = *time;
    s.pos = {*lat, *lon, calt >= 0 ? t.number(r, calt).value_or(0) : 0};
    if (cve >= 0 && cvn >= 0 && cvu >= 0) {
      const auto e = t.number(r, cve), n = t.number(r, cvn), u = t.number(r, cvu);
      if (e && n && u) s.vel_enu = Eigen::Vector3d(*e, *n, *u);
    }
    if (cy >= 0 && cp >= 0 && cr >= 0) {
      const auto y = t.number(r, cy), p = t.number(r, cp), ro = t.number(r, cr);
      if (y && p && ro) s.q_world_body = geo::attitude_from_ypr_deg(*y, *p, *ro);
    }
    if (!s.q_world_body && cqw >= 0 && cqx >= 0 && cqy >= 0 && cqz >= 0) {
      const auto w = t.number(r, cqw), x = t.number(r, cqx), y = t.number(r, cqy), z = t.number(r, cqz);
      if (w && x && y && z) {
        const Eigen::Quaterniond q(*w, *x, *y, *z);
        if (q.norm() > 0.5) s.q_world_body = q.normalized();
      }
    }
    track.samples.push_back(s);
    lines.push_back(t.line(r));
  }
  return finish(std::move(track), lines);
}

GnssTrack read_ulog_track(const fs::path& file) {
  const ULog log = ULog::read(file);
  const ULog::Topic* gps = log.topic("vehicle_gps_position");
  if (!gps || gps->size() == 0) gps = log.topic("sensor_gps");
  if (!gps || gps->size() == 0)
    throw Error(file.string() + ": no vehicle_gps_position or sensor_gps samples: the log has no GNSS track");
  // The receiver's UTC time gives the offset from the log's boot clock (the median of the
  // samples that have one).
  std::vector<double> offsets;
  if (gps->has("time_utc_usec"))
    for (std::size_t i = 0; i < gps->size(); ++i)
      if (const double u = gps->value(i, "time_utc_usec"); u > 1e15)
        offsets.push_back(u - static_cast<double>(gps->timestamp_us(i)));
  Timestamp offset_ns = 0;
  if (!offsets.empty()) {
    std::nth_element(offsets.begin(), offsets.begin() + offsets.size() / 2, offsets.end());
    offset_ns = static_cast<Timestamp>(std::llround(offsets[offsets.size() / 2])) * 1000;
  }
  const bool deg = gps->has("latitude_deg");
  GnssTrack track;
  track.source = file.string();
  for (std::size_t i = 0; i < gps->size(); ++i) {
    if (gps->has("fix_type") && gps->value(i, "fix_type") < 2) continue;
    TrackSample s;
    s.t_ns = static_cast<Timestamp>(gps->timestamp_us(i)) * 1000 + offset_ns;
    s.pos.lat_deg = deg ? gps->value(i, "latitude_deg") : gps->value(i, "lat") * 1e-7;
    s.pos.lon_deg = deg ? gps->value(i, "longitude_deg") : gps->value(i, "lon") * 1e-7;
    s.pos.alt_m = gps->has("altitude_ellipsoid_m") ? gps->value(i, "altitude_ellipsoid_m")
                  : gps->has("alt_ellipsoid")      ? gps->value(i, "alt_ellipsoid") * 1e-3
                                                   : gps->value(i, "alt") * 1e-3;
    if (gps->has("vel_n_m_s") && gps->has("vel_e_m_s") && gps->has("vel_d_m_s"))
      s.vel_enu = Eigen::Vector3d(gps->value(i, "vel_e_m_s"), gps->value(i, "vel_n_m_s"), -gps->value(i, "vel_d_m_s"));
    track.samples.push_back(s);
  }
  // Attitude: the nearest vehicle_attitude sample (they come at 50-250 Hz).
  if (const ULog::Topic* att = log.topic("vehicle_attitude"))
    attach_nearest_attitude(
        track, att->size(), [&](std::size_t k) { return static_cast<double>(track.samples[k].t_ns - offset_ns) * 1e-3; },
        [&](std::size_t j) { return static_cast<double>(att->timestamp_us(j)); },
        [&](std::size_t j) {
          return geo::attitude_from_px4(att->value(j, "q[0]"), att->value(j, "q[1]"), att->value(j, "q[2]"),
                                        att->value(j, "q[3]"));
        });
  return finish(std::move(track), {});
}

GnssTrack read_dataflash_track(const fs::path& file, int leap_seconds) {
  const DataFlash log = DataFlash::read(file);
  const DataFlash::Type* gps = log.type("GPS");
  if (!gps || !gps->has("GWk") || !gps->has("GMS"))
    throw Error(file.string() + ": the log has no GPS records with a week time (GWk, GMS)");
  GnssTrack track;
  track.source = file.string();
  std::vector<double> boot_us;
  for (std::size_t i = 0; i < gps->size(); ++i) {
    if (gps->value(i, "Status") < 3) continue;
    TrackSample s;
    s.t_ns = utc_from_gps_week(static_cast<int>(gps->value(i, "GWk")), static_cast<std::int64_t>(gps->value(i, "GMS")),
                               leap_seconds);
    s.pos = {gps->value(i, "Lat"), gps->value(i, "Lng"), gps->value(i, "Alt")};
    if (gps->has("Spd") && gps->has("GCrs") && gps->has("VZ")) {
      const double v = gps->value(i, "Spd"), c = gps->value(i, "GCrs") * M_PI / 180;
      s.vel_enu = Eigen::Vector3d(v * std::sin(c), v * std::cos(c), -gps->value(i, "VZ"));
    }
    track.samples.push_back(s);
    boot_us.push_back(static_cast<double>(gps->time_us(i)));
  }
  // Attitude: the nearest ATT record (they come at 10-25 Hz), by the log's boot time.
  if (const DataFlash::Type* att = log.type("ATT"))
    attach_nearest_attitude(
        track, att->size(), [&](std::size_t k) { return boot_us[k]; },
        [&](std::size_t j) { return static_cast<double>(att->time_us(j)); },
        [&](std::size_t j) { return geo::attitude_from_ypr_deg(att->value(j, "Yaw"), att->value(j, "Pitch"), att->value(j, "Roll")); });
  return finish(std::move(track), {});
}

std::vector<Timestamp> read_dataflash_exposures(const fs::path& file, int leap_seconds) {
  const DataFlash log = DataFlash::read(file);
  const DataFlash::Type* cam = log.type("CAM") ? log.type("CAM") : log.type("TRIG");
  if (!cam) throw Error(file.string() + ": the log has no CAM or TRIG records (is CAM_FEEDBACK or triggering set up?)");
  const auto offset = log.utc_offset_ns(leap_seconds);
  if (!offset) throw Error(file.string() + ": the log has no GPS fix with a week time to put its exposures in UTC");
  std::vector<Timestamp> out;
  for (std::size_t i = 0; i < cam->size(); ++i) out.push_back(static_cast<Timestamp>(cam->time_us(i)) * 1000 + *offset);
  return out;
}

GnssTrack read_nmea_track(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw Error("cannot read '" + file.string() + "'");
  GnssTrack track;
  track.source = file.string();
  std::vector<int> lines;
  std::optional<Timestamp> day;  // UTC midnight of the latest RMC's date
  std::optional<Eigen::Vector3d> vel;
  std::string line;
  int n = 0, bad = 0;
  while (std::getline(in, line)) {
    ++n;
    const auto dollar = line.find('$');  // a logger's prefix before the sentence is allowed
    if (dollar == std::string::npos) continue;
    std::string problem;
    NmeaProblem kind;
    const std::optional<NmeaFix> f = parse_nmea(line.substr(dollar), &problem, &kind);
    if (!f) {
      if (kind == NmeaProblem::kChecksum) ++bad;
      if (kind == NmeaProblem::kMalformed)
        throw Error(file.string() + ":" + std::to_string(n) + ": cannot read the sentence '" + line + "': " + problem);
      continue;
    }
    if (f->type == "RMC" && f->quality == 1) {
      day = utc_ns(f->year, f->month, f->day);
      if (std::isfinite(f->speed_knots) && std::isfinite(f->course_deg)) {
        const double v = f->speed_knots * 1852.0 / 3600.0, c = f->course_deg * M_PI / 180;
        vel = Eigen::Vector3d(v * std::sin(c), v * std::cos(c), 0);
      }
    } else if (f->type == "GGA" && day && f->has_position) {
      TrackSample s;
      s.t_ns = *day + seconds_to_ns(f->seconds_of_day);
      s.pos = {f->lat_deg, f->lon_deg,
               (std::isfinite(f->alt_m) ? f->alt_m : 0) + (std::isfinite(f->geoid_sep_m) ? f->geoid_sep_m : 0)};
      s.vel_enu = vel;
      track.samples.push_back(s);
      lines.push_back(n);
    }
  }
  if (track.samples.empty() && bad > 0)
    throw Error(file.string() + ": every sentence failed its checksum (" + std::to_string(bad) + ")");
  return finish(std::move(track), lines);
}

GnssTrack read_gnss_track(const fs::path& file, const TrackCsvColumns& columns) {
  if (!fs::exists(file)) throw Error("track '" + file.string() + "' does not exist");
  const std::string ext = to_lower(file.extension().string());
  if (ext == ".ulg") return read_ulog_track(file);
  if (ext == ".bin") return read_dataflash_track(file);
  if (ext == ".nmea" || ext == ".gps") return read_nmea_track(file);
  // Anything else: NMEA when its first non-blank line is a sentence ("$GPGGA,..."), else CSV.
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line) && trim(line).empty()) {
  }
  if (trim(line).rfind("$", 0) == 0) return read_nmea_track(file);
  return read_csv_track(file, columns);
}

Interpolation parse_interpolation(const std::string& name) {
  if (name == "linear") return Interpolation::kLinear;
  if (name == "hermite") return Interpolation::kHermite;
  throw Error("interpolation '" + name + "': use linear or hermite");
}

TrackInterpolator::TrackInterpolator(const GnssTrack& track, Interpolation method, double max_gap_s)
    : method_(method), max_gap_s_(max_gap_s), frame_(track.samples.at(0).pos) {
  const std::size_t n = track.samples.size();
  for (const TrackSample& s : track.samples) {
    t_.push_back(s.t_ns);
    p_.push_back(frame_.forward(s.pos));
    q_.push_back(s.q_world_body);
  }
  // Velocities: the log's, else central differences (one-sided at the ends).
  v_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (track.samples[i].vel_enu) {
      v_[i] = *track.samples[i].vel_enu;
      continue;
    }
    const std::size_t a = i == 0 ? 0 : i - 1, b = i + 1 == n ? n - 1 : i + 1;
    v_[i] = (p_[b] - p_[a]) / ns_to_seconds(t_[b] - t_[a]);
  }
}

std::optional<TrackState> TrackInterpolator::state(Timestamp t) const {
  if (t < t_.front() || t > t_.back()) return std::nullopt;
  std::size_t i = std::upper_bound(t_.begin(), t_.end(), t) - t_.begin();
  if (i == t_.size()) i = t_.size() - 1;
  const std::size_t a = i - 1, b = i;
  const double dt = ns_to_seconds(t_[b] - t_[a]);
  if (dt > max_gap_s_) return std::nullopt;
  const double u = ns_to_seconds(t - t_[a]) / dt;
  TrackState s;
  s.gap_s = dt;
  if (method_ == Interpolation::kLinear) {
    s.p_enu = p_[a] + (p_[b] - p_[a]) * u;
    s.v_enu = (p_[b] - p_[a]) / dt;
  } else {
    const double u2 = u * u, u3 = u2 * u;
    s.p_enu = (2 * u3 - 3 * u2 + 1) * p_[a] + (u3 - 2 * u2 + u) * dt * v_[a] + (-2 * u3 + 3 * u2) * p_[b] +
              (u3 - u2) * dt * v_[b];
    s.v_enu = ((6 * u2 - 6 * u) * p_[a] + (3 * u2 - 4 * u + 1) * dt * v_[a] + (-6 * u2 + 6 * u) * p_[b] +
               (3 * u2 - 2 * u) * dt * v_[b]) /
              dt;
  }
  if (q_[a] && q_[b])
    s.q_world_body = q_[a]->slerp(u, *q_[b]);
  else if (q_[a] || q_[b])
    s.q_world_body = u < 0.5 ? (q_[a] ? q_[a] : q_[b]) : (q_[b] ? q_[b] : q_[a]);
  return s;
}

std::string TrackInterpolator::why_not(Timestamp t) const {
  if (t < t_.front()) return "before the track starts (" + iso8601_utc(t_.front()) + ")";
  if (t > t_.back()) return "after the track ends (" + iso8601_utc(t_.back()) + ")";
  const std::size_t i = std::upper_bound(t_.begin(), t_.end(), t) - t_.begin();
  if (i > 0 && i < t_.size() && ns_to_seconds(t_[i] - t_[i - 1]) > max_gap_s_)
    return "in a " + format_number(std::round(ns_to_seconds(t_[i] - t_[i - 1]) * 10) / 10) +
           " s gap of the track (max_gap_s " + format_number(max_gap_s_) + ")";
  return "";
}

}  // namespace skyfix
