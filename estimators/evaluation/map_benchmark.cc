#include "skyfix/estimators/evaluation/map_benchmark.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/core/msg/message.h"
#include "skyfix/estimators/localization/naive_baseline.h"
#include "skyfix/estimators/matching/matcher.h"

namespace skyfix {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// source raster pixel -> map raster pixel near `at`, as an affine fitted through lat/lon at
// three points (exact for rasters in one projected CRS, and to well under a pixel otherwise).
cv::Matx33d source_to_map(const GeoRaster& source, const GeoRaster& map, const Eigen::Vector2d& at) {
  cv::Point2f s[3], m[3];
  const Eigen::Vector2d d[3] = {{0, 0}, {100, 0}, {0, 100}};
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector2d p = at + d[k];
    const Eigen::Vector2d q = map.latlon_to_pixel(source.pixel_to_latlon(p));
    s[k] = cv::Point2f(float(d[k].x()), float(d[k].y()));
    m[k] = cv::Point2f(float(q.x()), float(q.y()));
  }
  const cv::Matx23d A(cv::getAffineTransform(s, m));
  // The affine was fitted about `at`; shift it back to raster coordinates.
  const cv::Matx33d T(1, 0, -at.x(), 0, 1, -at.y(), 0, 0, 1);
  return cv::Matx33d(A(0, 0), A(0, 1), A(0, 2), A(1, 0), A(1, 1), A(1, 2), 0, 0, 1) * T;
}

std::string num(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(decimals);
  s << v;
  return s.str();
}

// A text field: quoted (quotes doubled) when it holds a comma, a quote or a space (stage text).
std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\" ") == std::string::npos) return v;
  std::string o = "\"";
  for (char ch : v) o += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return o + "\"";
}

template <class R, class Key>
std::vector<std::string> ordered_unique(const std::vector<R>& rows, Key key) {
  std::vector<std::string> out;
  for (const auto& r : rows)
    if (std::find(out.begin(), out.end(), key(r)) == out.end()) out.push_back(key(r));
  return out;
}
}  // namespace

void BenchMapOptions::declare(Schema<BenchMapOptions>& s) {
  using T = BenchMapOptions;
  s.param("tile_px", &T::tile_px).range(64, 8192).unit("px").doc("map tile size (the naive approach always uses 256)");
  s.param("overlap", &T::overlap).range(0, 0.9).doc("map tile overlap");
  s.param("map_features", &T::map_features).range(10, 100000).doc("features per map tile");
  s.param("query_features", &T::query_features).range(10, 100000).doc("features per query frame");
}

BenchDataset make_bench_dataset(std::string name, std::vector<NamedRaster> map, const GeoRaster& source,
                                const sim::QueryOptions& q) {
  if (map.empty()) throw Error("bench data set '" + name + "': no map raster");
  BenchDataset d;
  d.name = std::move(name);
  d.map = std::move(map);
  d.queries = sim::make_queries(source, q);
  const int zone = map_utm_zone(d.map).first;
  for (const auto& f : d.queries) {
    const auto u = geo::to_utm(f.truth, zone);
    d.truth_en.emplace_back(u.easting_m, u.northing_m);
  }
  return d;
}

BenchFeatures builtin_features(const std::string& kind) {
  static const std::set<std::string> kinds{"sift", "rootsift", "orb", "akaze"};
  if (!kinds.count(kind)) throw Error("unknown feature kind '" + kind + "' (sift, rootsift, orb, akaze)");
  BenchFeatures b;
  b.label = kind;
  FeatureOptions fo;
  fo.kind = kind == "rootsift" ? "sift" : kind;
  fo.rootsift = kind == "rootsift";
  b.builtin = fo;
  return b;
}

BenchFeatures stage_features(const FeatureStage& stage, std::string label) {
  BenchFeatures b;
  b.label = label.empty() ? stage.spec().str() : std::move(label);
  b.stage = std::make_shared<const FeatureStage>(stage);
  return b;
}

ImageFeaturesFn BenchFeatures::extractor(int n) const {
  MapBuildOptions o;
  apply(o, n);
  return map_extractor(o);
}

void BenchFeatures::apply(MapBuildOptions& o, int n) const {
  if (stage) {
    o.stage = std::make_shared<const FeatureStage>(stage->with("n_features", std::int64_t{n}));
  } else {
    o.features = *builtin;
    o.features.n_features = n;
  }
}

FeatureSet prepare_features(const BenchDataset& d, const BenchFeatures& features, const BenchMapOptions& o, bool naive) {
  FeatureSet f;
  f.kind = features.label;
  MapBuildOptions bo;
  bo.tile_px = o.tile_px;
  bo.overlap = o.overlap;
  features.apply(bo, o.map_features);
  bo.keep_images = true;  // the tile matcher's dense check reads them
  const auto t0 = Clock::now();
  f.db = std::make_shared<const MapDatabase>(build_map(d.map, bo));
  if (naive) {
    bo.tile_px = 256, bo.overlap = 0.5;  // the protocol's naive tiling
    f.naive_db = std::make_shared<const MapDatabase>(build_map(d.map, bo));
  }
  f.map_build_s = ms_since(t0) / 1000;
  const ImageFeaturesFn ex = features.extractor(o.query_features);
  const auto t1 = Clock::now();
  for (const auto& q : d.queries) {
    f.queries.push_back(ex(q.image, cv::Mat()));
    f.queries.back().image.pixels = q.image;  // for the dense check
  }
  f.extract_ms = d.queries.empty() ? 0 : ms_since(t1) / d.queries.size();
  return f;
}

CellResult run_cell(const BenchDataset& d, const FeatureSet& f, const std::string& matcher, const std::string& filter,
                    const TileMatcherOptions& base, double radius_m, const CellStages& stages) {
  CellResult c;
  c.dataset = d.name, c.features = f.kind, c.matcher = matcher, c.filter = filter;
  c.extract_ms = f.extract_ms, c.map_build_s = f.map_build_s;
  std::vector<LocalizeResult> results;
  results.reserve(f.queries.size());
  if (matcher == "naive") {
    if (filter != "ransac") throw Error("the naive approach has its own RANSAC; its filter is 'ransac'");
    if (!f.naive_db) throw Error("run_cell: the naive approach needs prepare_features(..., naive = true)");
    const auto t0 = Clock::now();
    for (const auto& q : f.queries) results.push_back(naive_localize(q, *f.naive_db));
    c.ms_per_frame = f.queries.empty() ? 0 : ms_since(t0) / f.queries.size();
  } else {
    if (!stages.matcher && matcher != "bf" && matcher != "flann")
      throw Error("unknown matcher '" + matcher + "' (bf, flann, naive, or a matcher stage)");
    TileMatcherOptions o = base;
    TileMatcherStages ts;
    if (stages.matcher) ts.match = stages.matcher->make();
    else o.matcher = matcher;
    if (stages.filter) ts.filter = stages.filter->make();
    else o.filter = filter;
    o.mode = "global";
    const auto t_setup = Clock::now();
    TileMatcher m(f.db, o, std::move(ts));  // builds the retrieval index
    c.setup_s = ms_since(t_setup) / 1000;
    const auto t0 = Clock::now();
    for (const auto& q : f.queries) results.push_back(m.localize_global(q));
    c.ms_per_frame = f.queries.empty() ? 0 : ms_since(t0) / f.queries.size();
  }
  double ratio_sum = 0;
  for (const auto& r : results) {
    c.fixes.push_back(r.pose);
    if (r.tile < 0 || r.matches.empty()) continue;
    int inl = 0;
    for (auto m : r.inlier_mask) inl += m ? 1 : 0;
    ratio_sum += double(inl) / r.matches.size();
    ++c.modelled;
  }
  c.inlier_ratio = c.modelled ? ratio_sum / c.modelled : NAN;
  c.score = score_fixes(c.fixes, d.truth_en, radius_m);
  return c;
}

std::vector<RotationResult> rotation_study(const std::string& dataset, const GeoRaster& map, const GeoRaster& source,
                                           const sim::QueryOptions& q, const BenchFeatures& features,
                                           const RotationOptions& o) {
  const ImageFeaturesFn ex = features.extractor(o.n_features);
  MatcherOptions mo;
  mo.method = "bf";
  mo.ratio = o.ratio;
  mo.mutual = true;
  sim::QueryOptions qo = q;
  qo.count = o.count;
  qo.yaw_min_deg = qo.yaw_max_deg = 0;
  // The places (the same at every angle: the centre is drawn first from the same seed).
  const auto places = sim::make_queries(source, qo);
  const int size = qo.size_px;
  const Eigen::Vector2d fc = frame_centre(cv::Size(size, size));
  std::vector<msg::Features> db_features;
  std::vector<cv::Matx33d> map_to_db;  // map px -> database frame px
  std::vector<cv::Matx33d> src_to_map;
  for (const auto& p : places) {
    const cv::Matx33d s2m = source_to_map(source, map, p.truth_px);
    const Eigen::Vector2d c = apply_homography(s2m, p.truth_px);
    const double scale = p.scale * std::sqrt(std::abs(s2m(0, 0) * s2m(1, 1) - s2m(0, 1) * s2m(1, 0)));
    // database frame px -> map px: north-up, the query's scale, centred on the place.
    const cv::Matx33d M(scale, 0, c.x() - scale * fc.x(), 0, scale, c.y() - scale * fc.y(), 0, 0, 1);
    cv::Mat img;
    cv::warpPerspective(map.image(), img, M, cv::Size(size, size), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                        cv::BORDER_CONSTANT);
    db_features.push_back(ex(img, cv::Mat()));
    map_to_db.push_back(M.inv());
    src_to_map.push_back(s2m);
  }
  std::vector<RotationResult> out;
  for (double angle : o.angles_deg) {
    qo.yaw_min_deg = qo.yaw_max_deg = angle;
    const auto frames = sim::make_queries(source, qo);
    RotationResult r;
    r.dataset = dataset, r.features = features.label, r.angle_deg = angle;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const msg::Features f = ex(frames[i].image, cv::Mat());
      ++r.frames;
      if (f.keypoints.empty() || db_features[i].keypoints.empty()) continue;
      const auto matches = match_features(f, db_features[i], mo);
      const cv::Matx33d truth = map_to_db[i] * src_to_map[i] * frames[i].frame_to_map;  // frame px -> db px
      const auto [from, to] = matched_points(f, db_features[i], matches);
      r.tentative += static_cast<int>(matches.size());
      for (std::size_t k = 0; k < from.size(); ++k) {
        const Eigen::Vector2d t = apply_homography(truth, {from[k].x, from[k].y});
        if ((t - Eigen::Vector2d(to[k].x, to[k].y)).norm() <= o.threshold_px) ++r.correct;
      }
      if (from.size() < 4) continue;
      const cv::Mat H = cv::findHomography(from, to, cv::RANSAC, o.threshold_px);
      if (H.empty()) continue;
      if ((apply_homography(cv::Matx33d(H), fc) - apply_homography(truth, fc)).norm() <= o.threshold_px)
        ++r.frames_matched;
    }
    out.push_back(r);
  }
  return out;
}

std::string cell_label(const CellResult& c) {
  return c.matcher == "naive" ? c.features + " + naive" : c.features + " + " + c.matcher + " + " + c.filter;
}

void write_cells_csv(const std::vector<CellResult>& cells, const std::filesystem::path& file) {
  std::ofstream f(file);
  if (!f) throw Error("cannot write " + file.string());
  f << "dataset,features,matcher,filter,frames,localized,rate,false_fixes,rejected,lost,median_m,p90_m,max_m,"
       "ms_per_frame,extract_ms,map_build_s,setup_s,inlier_ratio,modelled\n";
  for (const auto& c : cells) {
    const auto& s = c.score;
    f << '"' << c.dataset << "\"," << csv_field(c.features) << ',' << csv_field(c.matcher) << ','
      << csv_field(c.filter) << ',' << s.frames << ','
      << s.localized << ',' << format_number(s.rate()) << ',' << s.false_fixes << ',' << s.rejected << ',' << s.lost
      << ',' << format_number(s.median_error_m) << ',' << format_number(s.p90_error_m) << ','
      << format_number(s.max_error_m) << ',' << format_number(c.ms_per_frame) << ',' << format_number(c.extract_ms)
      << ',' << format_number(c.map_build_s) << ',' << format_number(c.setup_s) << ',' << format_number(c.inlier_ratio)
      << ',' << c.modelled << '\n';
  }
  if (!f) throw Error("cannot write " + file.string());
}

void write_rotation_csv(const std::vector<RotationResult>& rows, const std::filesystem::path& file) {
  std::ofstream f(file);
  if (!f) throw Error("cannot write " + file.string());
  f << "dataset,features,angle_deg,frames,tentative,correct,matching_rate,frames_matched\n";
  for (const auto& r : rows)
    f << '"' << r.dataset << "\"," << csv_field(r.features) << ',' << format_number(r.angle_deg) << ',' << r.frames << ','
      << r.tentative << ',' << r.correct << ',' << format_number(r.matching_rate()) << ',' << r.frames_matched << '\n';
  if (!f) throw Error("cannot write " + file.string());
}

std::string cells_markdown(const std::vector<CellResult>& cells, const std::vector<std::string>& metrics) {
  auto want = [&](const char* m) { return metrics.empty() || std::find(metrics.begin(), metrics.end(), m) != metrics.end(); };
  std::ostringstream md;
  for (const auto& ds : ordered_unique(cells, [](const CellResult& c) { return c.dataset; })) {
    md << "**" << ds << "**\n\n| method |";
    std::string rule = "|---|";
    if (want("rate")) md << " localized | rate |", rule += "---|---|";
    if (want("false_fixes")) md << " false fixes |", rule += "---|";
    if (want("error")) md << " median error | p90 error |", rule += "---|---|";
    if (want("inlier_ratio")) md << " inlier ratio |", rule += "---|";
    if (want("time")) md << " ms/frame | features ms/frame |", rule += "---|---|";
    md << "\n" << rule << "\n";
    for (const auto& c : cells) {
      if (c.dataset != ds) continue;
      const auto& s = c.score;
      md << "| " << cell_label(c) << " |";
      if (want("rate")) md << ' ' << s.localized << '/' << s.frames << " | " << num(100 * s.rate(), 1) << "% |";
      if (want("false_fixes")) md << ' ' << s.false_fixes << " |";
      auto metres = [](double v) { return std::isfinite(v) ? num(v, 2) + " m" : std::string("-"); };
      if (want("error")) md << ' ' << metres(s.median_error_m) << " | " << metres(s.p90_error_m) << " |";
      if (want("inlier_ratio")) md << ' ' << num(c.inlier_ratio, 2) << " |";
      if (want("time")) md << ' ' << num(c.ms_per_frame, 1) << " | " << num(c.extract_ms, 1) << " |";
      md << "\n";
    }
    md << "\n";
  }
  return md.str();
}

namespace {
std::string jnum(double v) { return std::isfinite(v) ? format_number(v) : "null"; }
std::string jstr(const std::string& v) { return "\"" + json_escape(v) + "\""; }
}  // namespace

std::string bench_json(const std::vector<CellResult>& cells, const std::vector<RotationResult>& rotation) {
  std::ostringstream j;
  j << "{\n  \"cells\": [";
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const auto& c = cells[i];
    const auto& s = c.score;
    j << (i ? "," : "") << "\n    {\"dataset\": " << jstr(c.dataset) << ", \"features\": " << jstr(c.features)
      << ", \"matcher\": " << jstr(c.matcher) << ", \"filter\": " << jstr(c.filter) << ", \"frames\": " << s.frames
      << ", \"localized\": " << s.localized << ", \"rate\": " << jnum(s.rate()) << ", \"false_fixes\": " << s.false_fixes
      << ", \"rejected\": " << s.rejected << ", \"lost\": " << s.lost << ", \"median_m\": " << jnum(s.median_error_m)
      << ", \"p90_m\": " << jnum(s.p90_error_m) << ", \"max_m\": " << jnum(s.max_error_m)
      << ", \"ms_per_frame\": " << jnum(c.ms_per_frame) << ", \"extract_ms\": " << jnum(c.extract_ms)
      << ", \"map_build_s\": " << jnum(c.map_build_s) << ", \"setup_s\": " << jnum(c.setup_s)
      << ", \"inlier_ratio\": " << jnum(c.inlier_ratio) << "}";
  }
  j << "\n  ],\n  \"rotation\": [";
  for (std::size_t i = 0; i < rotation.size(); ++i) {
    const auto& r = rotation[i];
    j << (i ? "," : "") << "\n    {\"dataset\": " << jstr(r.dataset) << ", \"features\": " << jstr(r.features)
      << ", \"angle_deg\": " << jnum(r.angle_deg) << ", \"frames\": " << r.frames << ", \"tentative\": " << r.tentative
      << ", \"correct\": " << r.correct << ", \"matching_rate\": " << jnum(r.matching_rate())
      << ", \"frames_matched\": " << r.frames_matched << "}";
  }
  j << "\n  ]\n}\n";
  return j.str();
}

std::string rotation_markdown(const std::vector<RotationResult>& rows) {
  std::ostringstream md;
  for (const auto& ds : ordered_unique(rows, [](const RotationResult& r) { return r.dataset; })) {
    std::vector<std::string> kinds;
    std::map<std::pair<std::string, double>, const RotationResult*> at;
    std::vector<double> angles;
    for (const auto& r : rows) {
      if (r.dataset != ds) continue;
      if (std::find(kinds.begin(), kinds.end(), r.features) == kinds.end()) kinds.push_back(r.features);
      if (std::find(angles.begin(), angles.end(), r.angle_deg) == angles.end()) angles.push_back(r.angle_deg);
      at[{r.features, r.angle_deg}] = &r;
    }
    md << "**" << ds << "**: matching rate (correct / tentative matches), and frames matched\n\n| rotation |";
    for (const auto& k : kinds) md << ' ' << k << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < kinds.size(); ++i) md << "---|";
    md << "\n";
    for (double a : angles) {
      md << "| " << num(a, 0) << "° |";
      for (const auto& k : kinds) {
        const auto it = at.find({k, a});
        if (it == at.end()) {
          md << " - |";
          continue;
        }
        const RotationResult& r = *it->second;
        md << ' ' << num(100 * r.matching_rate(), 1) << "% (" << r.frames_matched << '/' << r.frames << ") |";
      }
      md << "\n";
    }
    md << "\n";
  }
  return md.str();
}

}  // namespace skyfix
