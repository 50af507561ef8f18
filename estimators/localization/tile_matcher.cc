#include "skyfix/estimators/localization/tile_matcher.h"

#include <Eigen/Dense>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iomanip>
#include <map>
#include <sstream>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/log.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/estimators/geometry/a_contrario.h"
#include "skyfix/estimators/geometry/gradient_alignment.h"
#include "skyfix/estimators/geometry/plane_pose.h"
#include "skyfix/estimators/geometry/single_match_fit.h"
#include "skyfix/estimators/geometry/terrain_pose.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/camera/gray_image.h"

namespace skyfix {

MatcherOptions TileMatcherOptions::matcher_options() const {
  MatcherOptions m;
  m.method = matcher;
  m.ratio = ratio;
  m.mutual = mutual;
  return m;
}

RobustFitOptions TileMatcherOptions::fit_options() const {
  RobustFitOptions f;
  f.method = fit_method;
  f.model = fit_model;
  f.threshold_px = threshold_px;
  f.min_inliers = 4;  // the gate decides, with a reason
  return f;
}

FgmOptions TileMatcherOptions::fgm_options() const {
  FgmOptions f;
  f.group_size = fgm_group_size;
  f.rings = fgm_rings;
  f.sectors = fgm_sectors;
  f.references = fgm_references;
  f.min_agreeing = fgm_min_agreeing;
  f.passes = fgm_passes;
  return f;
}

std::optional<Eigen::Vector2d> nadir_pixel(const Eigen::Quaterniond& q_world_camera, double fx, double fy, double cx,
                                           double cy) {
  const Eigen::Vector3d d = q_world_camera.conjugate() * Eigen::Vector3d(0, 0, -1);  // down, in the camera frame
  if (d.z() <= 1e-6) return std::nullopt;
  return Eigen::Vector2d(cx + fx * d.x() / d.z(), cy + fy * d.y() / d.z());
}

Eigen::Vector2d apply_homography(const cv::Matx33d& H, const Eigen::Vector2d& p, Eigen::Matrix2d* J) {
  const double x = p.x(), y = p.y();
  const double w = H(2, 0) * x + H(2, 1) * y + H(2, 2);
  const double u = (H(0, 0) * x + H(0, 1) * y + H(0, 2)) / w, v = (H(1, 0) * x + H(1, 1) * y + H(1, 2)) / w;
  if (J) {
    *J << (H(0, 0) - u * H(2, 0)) / w, (H(0, 1) - u * H(2, 1)) / w,  //
        (H(1, 0) - v * H(2, 0)) / w, (H(1, 1) - v * H(2, 1)) / w;
  }
  return {u, v};
}

TileMatcher::TileMatcher(std::shared_ptr<const MapDatabase> db, const TileMatcherOptions& o, TileMatcherStages stages)
    : TileMatcher(in_memory_map(std::move(db)), o, std::move(stages)) {}

TileMatcher::TileMatcher(std::shared_ptr<const TileMap> map, const TileMatcherOptions& o, TileMatcherStages stages)
    : map_(std::move(map)), o_(o), stages_(std::move(stages)) {
  if (!map_ || map_->size() == 0) throw Error("tile_matcher: the map has no tiles");
  if (o_.min_scale >= o_.max_scale) throw Error("tile_matcher: min_scale must be below max_scale");
  const MapInfo& info = map_->info();
  map_sigma_m_ = o_.map_sigma_m >= 0                   ? o_.map_sigma_m
                 : std::isfinite(info.map_sigma_m) ? info.map_sigma_m
                                                   : kDefaultMapSigmaM;
  if (!o_.dem.empty()) dem_ = std::make_shared<const Dem>(Dem::load(dem_spec_of(o_)));
  if (map_->size() <= o_.exhaustive_tiles) return;
  const bool codes = o_.retrieval != "vote" && map_->global_index();
  if (o_.retrieval == "codes" && !codes)
    throw Error("tile_matcher: retrieval = \"codes\", but the map has no global index (a raster tiled in memory, or a "
                "database built before them: run `skyfix db index FILE`); use retrieval = \"auto\" or \"vote\"");
  if (codes) {
    ranking_ = "codes";
    return;
  }
  build_vote_index();
}

void TileMatcher::build_vote_index() {
  // Every tile's descriptors in one index: the whole map's features in memory.
  std::vector<cv::Mat> rows;
  tile_features_.assign(map_->size(), 0);
  for (int id = 0; id < map_->size(); ++id) {
    const auto t = map_->tile(id);
    tile_features_[id] = static_cast<int>(t->features.keypoints.size());
    if (t->features.descriptors.empty()) continue;
    rows.push_back(t->features.descriptors);
    row_tile_.insert(row_tile_.end(), t->features.descriptors.rows, id);
  }
  if (rows.empty()) return;
  ranking_ = "vote";
  cv::vconcat(rows, all_descriptors_);
  // LSH without multi-probe for binary descriptors: ORB's clustered codes make probing
  // neighbouring buckets slow, and the vote tolerates the lower recall.
  if (all_descriptors_.type() == CV_8U)
    index_ = std::make_unique<cv::flann::Index>(all_descriptors_, cv::flann::LshIndexParams(12, 20, 0),
                                                cvflann::FLANN_DIST_HAMMING);
  else
    index_ = std::make_unique<cv::flann::Index>(all_descriptors_, cv::flann::KDTreeIndexParams(4));
}

TileMatcher::~TileMatcher() = default;

void TileMatcher::check_features(const msg::Features& q) const {
  const std::string& have = map_->info().extractor;
  if (!q.extractor.empty() && q.extractor != have)
    throw Error("tile_matcher: the frames have " + q.extractor + " features but the map holds " + have +
                " features; build the map with the same extractor (skyfix db build --features ...; a raster map "
                "tiled in open(): the tile_matcher's `extractor`)");
}

std::vector<std::pair<int, double>> TileMatcher::rank_tiles(const msg::Features& q, int at_least) const {
  check_features(q);
  std::vector<std::pair<int, double>> ranked;
  if (ranking_ == "codes" && !q.descriptors.empty())
    return map_->global_index()->rank(q, std::max(o_.candidates, at_least));
  if (!index_ || q.descriptors.empty()) {
    for (int id = 0; id < map_->size(); ++id) ranked.emplace_back(id, 0.0);
    return ranked;
  }
  const int k = std::min<int>(o_.vote_neighbours, all_descriptors_.rows);
  cv::Mat idx, dist;
  cv::Mat qd = q.descriptors;
  if (qd.type() != all_descriptors_.type()) qd.convertTo(qd, all_descriptors_.type());
  index_->knnSearch(qd, idx, dist, k, cv::flann::SearchParams(32));
  std::vector<double> votes(map_->size(), 0);
  double total = 0;
  for (int r = 0; r < idx.rows; ++r) {
    int seen[64];
    int ns = 0;
    for (int c = 0; c < k; ++c) {
      const int row = idx.at<int>(r, c);
      if (row < 0 || row >= static_cast<int>(row_tile_.size())) continue;
      const int tile = row_tile_[row];
      if (std::find(seen, seen + ns, tile) != seen + ns) continue;  // one vote per tile per descriptor
      seen[ns++] = tile;
      votes[tile] += 1;
      total += 1;
    }
  }
  const double n_all = static_cast<double>(all_descriptors_.rows);
  for (int id = 0; id < map_->size(); ++id) {
    const double expected = total * tile_features_[id] / n_all;
    ranked.emplace_back(id, votes[id] - expected);
  }
  std::stable_sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  return ranked;
}

namespace {

// log10 NFA of the pairs (from -> to) under H, with the data-driven background (a_contrario.h).
// `counts` (none: all): whether a pair counts, from where H puts its source point. `agree`
// (none: all): whether a pair's keypoints agree with H, which a pair must to be an inlier; a
// pair of the null hypothesis does with probability p_agree.
double nfa_of(const cv::Matx33d& H, const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& to,
              int sample_size, double area, const std::function<bool(const cv::Point2f&)>& counts = nullptr,
              const std::vector<unsigned char>* agree = nullptr, double p_agree = 1) {
  std::vector<double> e(from.size());
  std::vector<cv::Point2f> predicted(e.size());
  std::vector<unsigned char> counted;
  if (counts) counted.resize(e.size());
  for (std::size_t i = 0; i < e.size(); ++i) {
    const Eigen::Vector2d p = apply_homography(H, {from[i].x, from[i].y});
    predicted[i] = cv::Point2f(static_cast<float>(p.x()), static_cast<float>(p.y()));
    e[i] = agree && !(*agree)[i] ? INFINITY : std::hypot(p.x() - to[i].x, p.y() - to[i].y);
    if (counts) counted[i] = counts(predicted[i]);
  }
  return a_contrario_nfa(e, to, predicted, sample_size, 1, area, 1, -20, counted, p_agree).log10_nfa;
}

// Whether frame point p lies within the convex hull of the inlier frame points: a homography's
// perspective terms are pinned down only over the points that fit it, and beyond them they
// bend the frame's centre off faster than a similarity does.
bool inside_inliers(const std::vector<cv::Point2f>& from, const std::vector<unsigned char>& inliers,
                    const Eigen::Vector2d& p) {
  std::vector<cv::Point2f> in, hull;
  for (std::size_t i = 0; i < from.size(); ++i)
    if (inliers[i]) in.push_back(from[i]);
  if (in.size() < 3) return false;
  cv::convexHull(in, hull);
  return cv::pointPolygonTest(hull, cv::Point2f(static_cast<float>(p.x()), static_cast<float>(p.y())), false) >= 0;
}

}  // namespace

namespace {

// What each descriptor match's keypoints imply of the model (NaN: unknown): the single-match
// search's hypotheses, and the agreement the a contrario test counts in guided matches.
struct MatchMotions {
  bool oriented = false;
  std::vector<double> rot, log_scale;
};

MatchMotions match_motions(const msg::Features& q, const msg::Features& t, const std::vector<cv::DMatch>& matches) {
  MatchMotions mm;
  mm.oriented = keypoint_angles_known(t.extractor);
  mm.rot.assign(matches.size(), NAN);
  mm.log_scale.assign(matches.size(), NAN);
  if (mm.oriented)
    for (std::size_t i = 0; i < matches.size(); ++i)
      std::tie(mm.rot[i], mm.log_scale[i]) = keypoint_motion(q.keypoints[matches[i].queryIdx], t.keypoints[matches[i].trainIdx]);
  return mm;
}

// The fresh matches of a guided round under the model H that drew them, when their keypoints'
// rotation and scale must also agree with it. Under the null hypothesis (a wrong model) that
// is chance, but not a small chance where the map's structure is aligned (section roads, crop
// rows) and the model's rotation and scale happen to be right: descriptor-alike features there
// agree in orientation too. So the chance is measured where the model is wrong by
// construction: guided matching again with the model moved by 4 guided radii in 8 directions,
// and the share of those matches that agree. It is at least the share of the tile's descriptor
// matches that agree (right ones among them, so that share errs high), and the share of the map
// features guided matching looked at (within 3 guided radii of where the model puts each fresh
// match's frame feature) that agree with that feature. Each dearer measurement runs only while
// agreement at the chance measured so far would beat `best` (the evidence so far).
double agreeing_nfa(const TileMatcherOptions& o, const msg::Features& q, const msg::Features& t, const cv::Matx33d& H,
                    const std::vector<cv::Point2f>& a, const MatchMotions& mm, const std::vector<int>& fresh_query,
                    const std::vector<cv::Point2f>& from, const std::vector<cv::Point2f>& to,
                    const std::vector<unsigned char>& agree, const SingleMatchFitOptions& single, double disc,
                    double best) {
  int n_agree = 0;
  for (std::size_t i = 0; i < a.size(); ++i) n_agree += keypoints_agree(H, a[i], mm.rot[i], mm.log_scale[i], single);
  const double p_descriptor = (n_agree + 1.0) / (a.size() + 2.0);
  double v = nfa_of(H, from, to, 0, disc, nullptr, &agree, p_descriptor);
  if (v < best) {
    long long near = 0, near_agree = 0;
    const double outer2 = 9 * o.guided_radius_px * o.guided_radius_px;
    for (std::size_t k = 0; k < from.size(); ++k) {
      const cv::KeyPoint& kq = q.keypoints[fresh_query[k]];
      const Eigen::Vector2d p = apply_homography(H, {from[k].x, from[k].y});
      for (const cv::KeyPoint& kt : t.keypoints) {
        const double dx = kt.pt.x - p.x(), dy = kt.pt.y - p.y();
        if (dx * dx + dy * dy > outer2) continue;
        const auto [r, l] = keypoint_motion(kq, kt);
        if (!std::isfinite(r) || !std::isfinite(l)) continue;
        ++near;
        near_agree += keypoints_agree(H, from[k], r, l, single);
      }
    }
    v = nfa_of(H, from, to, 0, disc, nullptr, &agree, std::max(p_descriptor, (near_agree + 1.0) / (near + 2.0)));
  }
  if (v < best) {
    long long moved = 0, moved_agree = 0;
    const double step = 4 * o.guided_radius_px;
    for (int d = 0; d < 8; ++d) {
      const cv::Matx33d T(1, 0, step * std::cos(d * M_PI / 4), 0, 1, step * std::sin(d * M_PI / 4), 0, 0, 1);
      const cv::Matx33d Hd = T * H;
      for (const auto& m : guided_matches(q, t, Hd, o.guided_radius_px, o.guided_ratio)) {
        const auto [r, l] = keypoint_motion(q.keypoints[m.queryIdx], t.keypoints[m.trainIdx]);
        ++moved;
        moved_agree += keypoints_agree(Hd, q.keypoints[m.queryIdx].pt, r, l, single);
      }
    }
    const double p_moved = (moved_agree + 1.0) / (moved + 2.0);
    v = std::max(v, nfa_of(H, from, to, 0, disc, nullptr, &agree, p_moved));
  }
  return v;
}

// One guided round's evidence for the model `fit` drew `g` around: the round's matches, less
// the features that built the model (its inliers among `matches`), are fresh. Lowers
// `fresh_nfa` and counts each test in `tests`.
void add_fresh_evidence(const TileMatcherOptions& o, const msg::Features& q, const msg::Features& t,
                        const FitResult& fit, const std::vector<cv::DMatch>& matches,
                        const std::vector<cv::DMatch>& g, const std::vector<cv::Point2f>& a, const MatchMotions& mm,
                        const SingleMatchFitOptions& single, double& fresh_nfa, int& tests) {
  const double disc = M_PI * o.guided_radius_px * o.guided_radius_px;
  std::vector<char> built(q.keypoints.size(), 0);
  for (std::size_t i = 0; i < matches.size(); ++i)
    if (fit.inliers[i]) built[matches[i].queryIdx] = 1;
  std::vector<cv::Point2f> from, to;
  std::vector<unsigned char> agree;
  std::vector<int> fresh_query;
  for (const auto& m : g)
    if (!built[m.queryIdx]) {
      fresh_query.push_back(m.queryIdx);
      from.push_back(q.keypoints[m.queryIdx].pt);
      to.push_back(t.keypoints[m.trainIdx].pt);
      if (mm.oriented) {
        const auto [r, l] = keypoint_motion(q.keypoints[m.queryIdx], t.keypoints[m.trainIdx]);
        agree.push_back(keypoints_agree(fit.H, from.back(), r, l, single));
      }
    }
  fresh_nfa = std::min(fresh_nfa, nfa_of(fit.H, from, to, 0, disc));
  ++tests;
  // Evidence matters near the bound: 1e6 below it, no verdict (nor the dense check's window)
  // can change.
  if (mm.oriented && !(fresh_nfa <= std::log10(o.expected_false_fixes) - 6)) {
    fresh_nfa = std::min(fresh_nfa, agreeing_nfa(o, q, t, fit.H, a, mm, fresh_query, from, to, agree, single, disc,
                                                 fresh_nfa));
    ++tests;
  }
}

// The model from the descriptor matches, by the filter: a stage's, RANSAC (with the
// single-match search behind it), or FGM.
FitResult fit_tile(const TileMatcherOptions& o, const TileMatcherStages& stages, const msg::Features& q,
                   const msg::Features& t, const std::vector<cv::DMatch>& matches, const std::vector<cv::Point2f>& a,
                   const std::vector<cv::Point2f>& b, const MatchMotions& mm, const SingleMatchFitOptions& single,
                   bool settled) {
  FitResult fit;
  if (stages.filter) {
    fit = stages.filter(q, t, matches);
    if (fit.inliers.size() != matches.size()) fit = FitResult{};  // a mask that is not one per match
  } else if (o.filter == "ransac") {
    fit = robust_fit(a, b, o.fit_options());
    if (o.single_match_search && o.fit_model == "similarity" && mm.oriented && !settled &&
        fit.n_inliers < o.track_accept_inliers) {
      // RANSAC's two-point samples rarely hold two right matches when a few percent are right
      // (another season); each single match still implies the model by its keypoints. Not
      // needed, nor paid for, when RANSAC's model is already clear (track_accept_inliers), or
      // another tile's is.
      FitResult s = fit_similarity_from_single_matches(a, b, mm.rot, mm.log_scale, single);
      if (s.ok && s.n_inliers > fit.n_inliers) fit = std::move(s);
    }
  } else {
    const std::vector<unsigned char> keep = fgm_filter(a, b, o.fgm_options());
    RobustFitOptions f = o.fit_options();
    if (o.filter == "fgm") f.method = "lmeds";  // FGM instead of RANSAC (docs/fgm.md)
    fit = robust_fit_subset(a, b, keep, f);
    if (o.filter == "fgm" && fit.ok) {
      // LMedS has no threshold: count as inliers the FGM survivors the model explains.
      fit.n_inliers = 0;
      for (std::size_t i = 0; i < a.size(); ++i) {
        fit.inliers[i] = keep[i] && transfer_error(fit.H, a[i], b[i]) <= o.threshold_px;
        fit.n_inliers += fit.inliers[i];
      }
    }
  }
  return fit;
}

// A homography through the final matches, when the search model was simpler (tilt). Beyond its
// inliers it is kept only where the matches show the perspective (an F-test).
void refine_to_homography(const TileMatcherOptions& o, const msg::Features& q, const msg::Features& t,
                          const std::vector<cv::DMatch>& matches, FitResult& fit) {
  if (!o.refine_homography || o.fit_model == "homography" || fit.n_inliers < 12) return;
  const auto [ga, gb] = matched_points(q, t, matches);
  RobustFitOptions h = o.fit_options();
  h.model = "homography";
  h.method = o.refine_method;
  FitResult f = robust_fit_subset(ga, gb, fit.inliers, h);
  if (f.ok && f.n_inliers >= fit.n_inliers * 0.9 &&
      (inside_inliers(ga, f.inliers, frame_centre(q.image_size)) ||
       homography_over_similarity_p(fit.H, f.H, ga, gb, fit.inliers, f.inliers) < o.refine_significance))
    fit = std::move(f);
}

// A contrario: the descriptor matches under the final model (AC-RANSAC: the model came from
// them; background: anywhere the tile has data, or as crowded as the matched map features are
// there); verify_tile takes the best of it and each guided round's fresh matches, each counted
// as a test. Of the descriptor matches only those the model puts where the map has data count:
// under that model the rest of the frame lies off the map (past the raster's edge, on its
// no-data pixels), where no match can be right, and would dilute the evidence of the part on
// it. Which matches count depends on their frame points, not on where they landed, so the test
// stays exact under the null hypothesis; the others' targets still estimate the background.
double descriptor_nfa(const std::vector<MapSource>& sources, const MapTile& t, const cv::Matx33d& H,
                      const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
  const cv::Size source = t.source >= 0 && t.source < static_cast<int>(sources.size())
                              ? cv::Size(sources[t.source].width, sources[t.source].height)
                              : cv::Size();
  const auto on_data = [&](const cv::Point2f& p) { return t.has_data(p, source); };
  return nfa_of(H, a, b, 4, t.data_area_px2(), on_data);
}

}  // namespace

CandidateResult TileMatcher::verify_tile(const msg::Features& q, const MapTile& t, std::vector<cv::DMatch>& matches,
                                         bool settled) const {
  CandidateResult c;
  c.tile = t.id;
  matches.clear();
  if (q.keypoints.empty() || t.features.keypoints.empty()) return c;
  matches = stages_.match ? stages_.match(q, t.features) : match_features(q, t.features, o_.matcher_options());
  // One match per map feature: such a cluster of look-alikes can out-vote the truth with a
  // collapsed model.
  matches = best_match_per_train(matches, t.features.keypoints.size());
  std::sort(matches.begin(), matches.end(), [](const cv::DMatch& x, const cv::DMatch& y) { return x.queryIdx < y.queryIdx; });
  c.matches = static_cast<int>(matches.size());
  if (c.matches < 8) return c;
  const auto [a, b] = matched_points(q, t.features, matches);  // also judged by the a contrario test below
  const MatchMotions mm = match_motions(q, t.features, matches);
  SingleMatchFitOptions single;
  single.threshold_px = o_.threshold_px;
  c.fit = fit_tile(o_, stages_, q, t.features, matches, a, b, mm, single, settled);
  // Guided matching: with the model found, look again near where it puts each feature. Each
  // round's matches, less the features that built the model they were drawn around (its
  // inliers), are fresh evidence for that model, for the a contrario test.
  double fresh_nfa = INFINITY;
  int fresh_tests = 0;
  for (int round = 0; c.fit.ok && round < o_.guided_rounds; ++round) {
    std::vector<cv::DMatch> g = guided_matches(q, t.features, c.fit.H, o_.guided_radius_px, o_.guided_ratio);
    add_fresh_evidence(o_, q, t.features, c.fit, matches, g, a, mm, single, fresh_nfa, fresh_tests);
    if (g.size() < 8) break;
    const auto [ga, gb] = matched_points(q, t.features, g);
    FitResult f = robust_fit(ga, gb, o_.fit_options());
    if (!f.ok || f.n_inliers <= c.fit.n_inliers) break;
    c.fit = std::move(f);
    matches = std::move(g);
    c.matches = static_cast<int>(matches.size());
  }
  if (c.fit.ok) refine_to_homography(o_, q, t.features, matches, c.fit);
  if (c.fit.ok) {
    c.center_utm = t.utm_of(apply_homography(c.fit.H, frame_centre(q.image_size)));
    c.log10_nfa = std::min(descriptor_nfa(map_->info().sources, t, c.fit.H, a, b), fresh_nfa) + std::log10(1.0 + fresh_tests);
  }
  return c;
}

namespace {

// The first gate a fit fails, or "" when it passes.
// expected_scale: map pixels per frame pixel the frame's known ground resolution implies (0: unknown).
std::string gate(const TileMatcherOptions& o, const cv::Matx33d& H, cv::Size frame, const Eigen::Vector2d& centre,
                 int inliers, double log10_nfa, double expected_scale) {
  std::ostringstream why;
  if (inliers < o.min_inliers) {
    why << inliers << " inliers < min_inliers " << o.min_inliers;
    return why.str();
  }
  if (!(log10_nfa <= std::log10(o.expected_false_fixes))) {
    why.precision(2);
    why << "not distinguishable from chance: NFA 1e" << std::fixed << log10_nfa << " > expected_false_fixes "
        << std::defaultfloat << o.expected_false_fixes << " (" << inliers << " inliers)";
    return why.str();
  }
  Eigen::Matrix2d J;
  apply_homography(H, centre, &J);
  if (J.determinant() <= 0) return "mirror-image homography (det <= 0)";
  const Eigen::Vector2d sv = J.jacobiSvd().singularValues();
  if (sv(1) <= 0 || sv(0) / sv(1) > o.max_anisotropy) {
    why << "anisotropy " << sv(0) / std::max(sv(1), 1e-12) << " > max_anisotropy " << o.max_anisotropy;
    return why.str();
  }
  const double scale = std::sqrt(J.determinant());
  if (scale < o.min_scale || scale > o.max_scale) {
    why << "scale " << scale << " outside [" << o.min_scale << ", " << o.max_scale << "]";
    return why.str();
  }
  if (expected_scale > 0 && (scale > expected_scale * o.scale_tolerance || scale < expected_scale / o.scale_tolerance)) {
    why << "scale " << scale << " is not the expected " << expected_scale << " within scale_tolerance "
        << o.scale_tolerance << " (height, focal length and map resolution say otherwise)";
    return why.str();
  }
  const double wc = H(2, 0) * centre.x() + H(2, 1) * centre.y() + H(2, 2);
  double worst = 0;
  for (double x : {-0.5, frame.width - 0.5})
    for (double y : {-0.5, frame.height - 0.5}) {
      const double w = (H(2, 0) * x + H(2, 1) * y + H(2, 2)) / wc;
      if (w <= 0) return "frame corner behind the map plane";
      worst = std::max(worst, std::abs(w - 1));
    }
  if (worst > o.max_perspective) {
    why << "perspective " << worst << " > max_perspective " << o.max_perspective;
    return why.str();
  }
  return "";
}

// The dense check of H (frame px of a level of `size` -> tile px): the frame's pixels brought
// to that level, against the tile's image where the tile has data. Not ok without pixels.
GradientAlignment dense_check(const msg::Image& frame, cv::Size size, const MapTile& t, const cv::Mat& tile_image,
                              const cv::Matx33d& H, int search_px) {
  if (frame.pixels.empty() || tile_image.empty() || size.area() == 0) return {};
  cv::Mat g = gray_image(frame.pixels);
  if (g.size() != size) cv::resize(g, g, size, 0, 0, cv::INTER_AREA);
  cv::Mat frame_valid = g > FeatureOptions{}.black_level;  // a black border is not image (as the extractor)
  if (!frame.mask.empty()) {
    cv::Mat m;
    cv::resize(frame.mask, m, size, 0, 0, cv::INTER_NEAREST);
    frame_valid &= m != 0;
  }
  const cv::Mat map = gray_image(tile_image), map_valid = t.data_mask();
  if (!map_valid.empty() && map_valid.size() != map.size()) return {};  // an image not of this tile
  GradientAlignmentOptions o;
  o.search_px = search_px;
  return gradient_alignment(g, frame_valid, map, map_valid, H, o);
}

}  // namespace

namespace {

// Heading variance: two frame points `off_px` above and below `at`, mapped to metres with
// their fit covariances; the spread across the line that joins them, over its length (their
// correlation left out: an upper bound). `fallback` when it cannot be had.
double heading_variance_deg2(const MapTile& t, const FitResult& fit, const std::vector<cv::Point2f>& a,
                             const std::vector<cv::Point2f>& b, const Eigen::Vector2d& at, double off_px,
                             double fallback) {
  const Eigen::Vector2d off(0, off_px);
  Eigen::Vector2d en_of[2];
  Eigen::Matrix2d cov_of[2];
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector2d f = at + (k == 0 ? -1.0 : 1.0) * off;
    const Eigen::Vector2d tp = apply_homography(fit.H, f);
    const Eigen::Matrix2d Ak = t.utm_jacobian(tp);
    en_of[k] = t.utm_of(tp);
    cov_of[k] = Ak * mapped_point_covariance(fit.H, a, b, fit.inliers, cv::Point2d(f.x(), f.y())) * Ak.transpose();
  }
  const Eigen::Vector2d d = en_of[1] - en_of[0];
  const double len = d.norm();
  if (!(len > 0 && cov_of[0].allFinite() && cov_of[1].allFinite())) return fallback;
  const Eigen::Vector2d n(-d.y() / len, d.x() / len);
  const double var_rad = n.dot((cov_of[0] + cov_of[1]) * n) / (len * len);
  return var_rad * std::pow(180 / M_PI, 2);
}

}  // namespace

LocalizeResult TileMatcher::verify(const msg::Features& q, const std::vector<std::pair<int, double>>& tiles,
                                   const std::optional<Eigen::Vector2d>& nadir_px, const char* search, double focal_px,
                                   double tests) const {
  check_features(q);
  LocalizeResult r;
  r.search = search;
  r.pose.source = "tile_matcher";
  if (tiles.empty()) {
    r.search = "none";
    r.pose.status = msg::FixStatus::kLost;
    r.pose.reason = "no map tile to search";
    return r;
  }
  std::vector<std::shared_ptr<const MapTile>> read;  // each candidate's tile, held while it may be the fix's
  std::vector<cv::DMatch> best_matches;
  const int best = verify_candidates(q, tiles, search, r, read, best_matches);
  if (best < 0) {
    r.pose.status = msg::FixStatus::kLost;
    int most = 0;
    for (const auto& c : r.candidates) most = std::max(most, c.matches);
    r.pose.reason = "no model on " + std::to_string(r.candidates.size()) + " tiles (most matches " +
                    std::to_string(most) + ")";
    return r;
  }
  const CandidateResult& c = r.candidates[best];
  r.map_tile = read[best];
  const MapTile& t = *r.map_tile;
  r.tile = c.tile;
  r.H = c.fit.H;
  r.matches = std::move(best_matches);
  r.inlier_mask = c.fit.inliers;
  r.pose.inliers = c.fit.n_inliers;
  r.scale = q.scale;
  // Every tile verified for this frame was a test; so were the levels searched before.
  r.log10_nfa = c.log10_nfa + std::log10(tests + static_cast<double>(r.candidates.size()));
  locate_fix(q, c, t, nadir_px, focal_px, r);
  std::string kept_by;
  const std::string why = judge_fix(q, c, t, r, kept_by);
  r.pose.status = why.empty() ? msg::FixStatus::kOk : msg::FixStatus::kRejected;
  r.pose.reason = why.empty() ? kept_by : why;
  return r;
}

// Every tile verified in order; the index of the candidate with the most inliers (-1: no
// model). Tracking stops at the first clear fix.
int TileMatcher::verify_candidates(const msg::Features& q, const std::vector<std::pair<int, double>>& tiles,
                                   const char* search, LocalizeResult& r,
                                   std::vector<std::shared_ptr<const MapTile>>& read,
                                   std::vector<cv::DMatch>& best_matches) const {
  int best = -1;
  std::vector<cv::DMatch> m;
  for (const auto& [tile, vote] : tiles) {
    read.push_back(map_->tile(tile));
    CandidateResult c = verify_tile(q, *read.back(), m, best >= 0 && r.candidates[best].fit.n_inliers >= o_.track_accept_inliers);
    c.vote = vote;
    r.candidates.push_back(std::move(c));
    const int k = static_cast<int>(r.candidates.size()) - 1;
    if (r.candidates[k].fit.ok && (best < 0 || r.candidates[k].fit.n_inliers > r.candidates[best].fit.n_inliers)) {
      if (best >= 0) read[best].reset();
      best = k;
      best_matches = m;
    } else {
      read[k].reset();  // not the fix's: the cache may evict it
    }
    // Tracking searches nearest tile first and stops at a clear fix: the prior already
    // says where the frame is, so there is no other place to rule out.
    if (std::string(search) == "tracking" && best == k && r.candidates[k].fit.n_inliers >= o_.track_accept_inliers) break;
  }
  return best;
}

// Where the fix puts the nadir (or the frame's centre), its heading, covariance (with the
// map's own error), height and attitude.
void TileMatcher::locate_fix(const msg::Features& q, const CandidateResult& c, const MapTile& t,
                             const std::optional<Eigen::Vector2d>& nadir_px, double focal_px, LocalizeResult& r) const {
  const MapInfo& info = map_->info();
  const Eigen::Vector2d centre = frame_centre(q.image_size);
  const Eigen::Vector2d at = nadir_px.value_or(centre);
  Eigen::Matrix2d JH;
  const Eigen::Vector2d tile_px = apply_homography(c.fit.H, at, &JH);
  const Eigen::Matrix2d A = t.utm_jacobian(tile_px);
  const Eigen::Vector2d en = t.utm_of(tile_px);
  const Eigen::Matrix2d J = A * JH;  // metres per frame pixel
  r.pose.east_m = en.x(), r.pose.north_m = en.y();
  r.pose.utm_zone = info.utm_zone;
  r.pose.north_hemisphere = info.north;
  const geo::LatLon ll = geo::from_utm({en.x(), en.y(), info.utm_zone, info.north});
  r.pose.lat_deg = ll.lat_deg, r.pose.lon_deg = ll.lon_deg;
  const Eigen::Vector2d up = J * Eigen::Vector2d(0, -1);
  const double grid_bearing = std::atan2(up.x(), up.y()) * 180 / M_PI;
  r.pose.heading_deg = geo::wrap_360(grid_bearing + geo::grid_convergence_deg(ll, info.utm_zone));
  const double m_per_px = std::sqrt(std::abs(J.determinant()));
  const double agl_m = focal_px * m_per_px;
  // Covariance of the fit at the reported point, tile pixels -> metres.
  const auto [a, b] = matched_points(q, t.features, r.matches);
  const Eigen::Matrix2d cov_px = mapped_point_covariance(c.fit.H, a, b, c.fit.inliers, cv::Point2d(at.x(), at.y()));
  r.pose.covariance_enu = Eigen::Matrix3d::Constant(NAN);
  // Plus the map's own absolute error: a fix is no better than the map it is read from.
  r.pose.covariance_enu.topLeftCorner<2, 2>() =
      A * cov_px * A.transpose() + Eigen::Matrix2d::Identity() * map_sigma_m_ * map_sigma_m_;
  r.pose.heading_var_deg2 = heading_variance_deg2(t, c.fit, a, b, at, q.image_size.height / 4.0, r.pose.heading_var_deg2);
  if (focal_px > 0) {
    r.pose.agl_m = agl_m;
    const auto ground = ground_at(t, en);
    // The camera's attitude from the frame px -> ground homography (plane_pose.h), in UTM grid
    // axes centred on the reported point; pitch and roll do not depend on the grid's rotation.
    Eigen::Matrix3d Hq;
    cv::cv2eigen(c.fit.H, Hq);
    Eigen::Matrix3d local = Eigen::Matrix3d::Identity();
    local.topRightCorner<2, 1>() = -en;
    const auto p = pose_from_plane_homography(local * t.px_to_utm_homography() * Hq, focal_px, focal_px,
                                              centre.x(), centre.y());
    if (p) {
      r.q_world_camera = p->q_world_camera;
      const Eigen::Vector3d ypr = geo::ypr_deg_from_attitude(p->q_world_camera * downward_camera_mount().conjugate());
      r.pose.pitch_deg = ypr.y();
      r.pose.roll_deg = ypr.z();
    }
    if (p && dem_ && locate_on_dem(q, t, c, nadir_px, focal_px, en, p->centre, p->q_world_camera, r)) return;
    r.pose.covariance_enu(2, 2) = std::pow(o_.altitude_sigma_rel * agl_m, 2);
    if (ground) {
      r.pose.ground_alt_m = ground->height;
      r.pose.ground_sigma_m = ground->sigma;
      r.pose.ground_source = ground->source;
      r.pose.alt_m = ground->height + agl_m;
      r.pose.covariance_enu(2, 2) += ground->sigma * ground->sigma;
    }
  }
}

std::optional<TileMatcher::Ground> TileMatcher::ground_at(const MapTile& t, const Eigen::Vector2d& en) const {
  const MapInfo& info = map_->info();
  if (dem_) {
    const geo::LatLon ll = geo::from_utm({en.x(), en.y(), info.utm_zone, info.north});
    if (const auto h = dem_->height(ll)) return Ground{*h, dem_->sigma_m(), "dem"};
    if (dem_misses_.fetch_add(1) == 0)
      SKYFIX_LOG_WARN("tile_matcher: the DEM has no height at a fix ({:.6f}, {:.6f}: off it, or NoData); such fixes "
                      "take their ground from the map's views, ground_alt_m, or none",
                      ll.lat_deg, ll.lon_deg);
  }
  if (std::isfinite(t.ground_alt_m)) return Ground{t.ground_alt_m, o_.ground_sigma_m, "views"};
  if (std::isfinite(o_.ground_alt_m)) return Ground{o_.ground_alt_m, o_.ground_sigma_m, "stated"};
  return std::nullopt;
}

bool TileMatcher::locate_on_dem(const msg::Features& q, const MapTile& t, const CandidateResult& c,
                                const std::optional<Eigen::Vector2d>& nadir_px, double focal_px,
                                const Eigen::Vector2d& en, const Eigen::Vector3d& plane_centre,
                                const Eigen::Quaterniond& plane_q, LocalizeResult& r) const {
  const MapInfo& info = map_->info();
  auto dem_at = [&](const Eigen::Vector2d& utm) { return dem_->height(geo::from_utm({utm.x(), utm.y(), info.utm_zone, info.north})); };
  const auto h0 = dem_at(en);
  if (!h0) return false;
  // Every match's map point lifted to the DEM, in a local frame about the homography's point at
  // its ground height; the frame's point beside it.
  std::vector<Eigen::Vector2d> img;
  std::vector<Eigen::Vector3d> world;
  for (int i = 0; i < static_cast<int>(r.matches.size()); ++i) {
    const auto& m = r.matches[i];
    const cv::Point2f tp = t.features.keypoints[m.trainIdx].pt;
    const Eigen::Vector2d utm = t.utm_of({tp.x, tp.y});
    const auto h = dem_at(utm);
    if (!h) continue;
    const cv::Point2f fp = q.keypoints[m.queryIdx].pt;
    img.emplace_back(fp.x, fp.y);
    world.emplace_back(utm.x() - en.x(), utm.y() - en.y(), *h - *h0);
  }
  // Ground that is flat across the matches (relief under 1% of the height) is the plane the
  // homography already solved exactly; a 3D pose over it is ill-conditioned.
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& w : world) lo = std::min(lo, w.z()), hi = std::max(hi, w.z());
  if (!(hi - lo > 0.01 * plane_centre.z())) return false;
  // The inlier threshold in frame pixels: threshold_px is in map pixels.
  Eigen::Matrix2d JH;
  apply_homography(c.fit.H, frame_centre(q.image_size), &JH);
  const double map_px_per_frame_px = std::sqrt(std::abs(JH.determinant()));
  TerrainPoseOptions po;
  po.threshold_px = std::max(1.0, o_.threshold_px / std::max(1e-6, map_px_per_frame_px));
  po.min_inliers = o_.min_inliers;
  const Eigen::Vector2d centre = frame_centre(q.image_size);
  const auto p = pose_from_ground_points(img, world, focal_px, focal_px, centre.x(), centre.y(), plane_q, plane_centre, po);
  if (!p || !p->centre_covariance.allFinite()) return false;
  // The reported point: where the ray through the nadir pixel (or the frame's centre) meets the
  // DEM. Not the camera's own position: a narrow lens leaves the pose's tilt and its position
  // across the view ambiguous together, while the points it maps from image to ground (and the
  // height) are well determined.
  const Eigen::Vector3d cam = p->centre + Eigen::Vector3d(en.x(), en.y(), *h0);
  const Eigen::Vector2d at = nadir_px.value_or(centre);
  const Eigen::Vector3d ray = p->q_world_camera * Eigen::Vector3d((at.x() - centre.x()) / focal_px,
                                                                  (at.y() - centre.y()) / focal_px, 1);
  const auto hit = intersect_ground([&](const Eigen::Vector2d& xy) { return dem_at(xy); }, cam, ray.normalized(),
                                    dem_->min_height(), dem_->max_height(), std::max(1.0, t.gsd_m * 8));
  if (!hit) return false;
  const Eigen::Vector2d point = hit->head<2>();
  const auto ground = dem_at(point);
  if (!ground) return false;
  r.pose.east_m = point.x(), r.pose.north_m = point.y();
  const geo::LatLon ll = geo::from_utm({point.x(), point.y(), info.utm_zone, info.north});
  r.pose.lat_deg = ll.lat_deg, r.pose.lon_deg = ll.lon_deg;
  r.pose.alt_m = cam.z();
  r.pose.ground_alt_m = *ground;
  r.pose.ground_sigma_m = dem_->sigma_m();
  r.pose.ground_source = "dem";
  r.pose.agl_m = cam.z() - *ground;
  // Horizontally the homography's covariance at the point (with the map's error), already in
  // the pose: the image-to-ground mapping near the nadir is what it measures, and its residuals
  // carry the relief it does not model. Vertically the 3D pose's height variance and the DEM's
  // error (it lifts every point alike).
  r.pose.covariance_enu.row(2).setZero();
  r.pose.covariance_enu.col(2).setZero();
  r.pose.covariance_enu(2, 2) = p->centre_covariance(2, 2) + std::pow(dem_->sigma_m(), 2);
  r.q_world_camera = p->q_world_camera;
  const Eigen::Vector3d ypr = geo::ypr_deg_from_attitude(p->q_world_camera * downward_camera_mount().conjugate());
  r.pose.pitch_deg = ypr.y();
  r.pose.roll_deg = ypr.z();
  return true;
}

// The gates, the dense check where the matches are not conclusive, and the ambiguity test: the
// reason the fix is rejected, or "" (then `kept_by` says what kept a doubtful one).
std::string TileMatcher::judge_fix(const msg::Features& q, const CandidateResult& c, const MapTile& t,
                                   LocalizeResult& r, std::string& kept_by) const {
  const Eigen::Vector2d centre = frame_centre(q.image_size);
  // The frame's known ground resolution (ground_scale; per pyramid level) against the tile's.
  const double frame_gsd = q.image.gsd_m;  // 0 on pyramid levels: their scale is what is searched
  const double expected_scale = frame_gsd > 0 && t.gsd_m > 0 ? frame_gsd / t.gsd_m : 0;
  std::string why = gate(o_, c.fit.H, q.image_size, centre, c.fit.n_inliers, r.log10_nfa, expected_scale);
  // The dense check (gradient_alignment.h), where the matches alone are not conclusive: it
  // keeps a model that fails the a contrario test alone, and rejects a fix that passes it
  // narrowly (within 1e3 of the bound) when the frame's pixels contradict it.
  const double bound = std::log10(o_.expected_false_fixes);
  const bool doubt = !why.empty() && !(r.log10_nfa <= bound) &&
                     gate(o_, c.fit.H, q.image_size, centre, c.fit.n_inliers, -INFINITY, expected_scale).empty();
  const bool narrow = why.empty() && o_.dense_veto_margin > 0 && r.log10_nfa > bound - 3;
  if (o_.dense_check && frame_ && (doubt || narrow)) {
    r.dense = dense_check(*frame_, q.image_size, t, t.image.empty() ? map_->tile_image(t.id) : t.image, c.fit.H,
                          o_.dense_search_px);
    if (r.dense.ok) {
      const double shift = std::hypot(r.dense.shift_px.x, r.dense.shift_px.y);
      std::ostringstream s;
      s.precision(3);
      s << "dense check: margin " << r.dense.margin_z << ", z " << r.dense.z << ", peak " << shift << " px from the model";
      if (doubt && r.dense.margin_z >= o_.dense_min_margin && shift <= o_.dense_max_shift_px) {
        why.clear();
        kept_by = "kept by the " + s.str();
      } else if (doubt) {
        why += "; " + s.str();
      } else {
        // The pixels contradict the matches: they line up too little, or clearly but
        // elsewhere (a look-alike placement near the true one: a model right in rotation and
        // scale, off by a field's width).
        const char* contradiction = r.dense.margin_z < o_.dense_veto_margin ? "margin < dense_veto_margin"
                                    : r.dense.margin_z >= o_.dense_min_margin && shift > o_.dense_max_shift_px
                                        ? "lined up clearly elsewhere"
                                        : nullptr;
        if (contradiction) {
          s << " (NFA 1e" << std::fixed << std::setprecision(2) << r.log10_nfa << ", " << contradiction << ")";
          why = "contradicted by the " + s.str();
        }
      }
    }
  }
  if (why.empty() && o_.ambiguity_ratio < 1) {
    for (const auto& other : r.candidates)
      if (other.fit.ok && &other != &c && (other.center_utm - c.center_utm).norm() > o_.ambiguity_distance_m &&
          other.fit.n_inliers >= o_.ambiguity_ratio * c.fit.n_inliers &&
          gate(o_, other.fit.H, q.image_size, centre, other.fit.n_inliers, r.log10_nfa - c.log10_nfa + other.log10_nfa,
               expected_scale)
              .empty()) {
        std::ostringstream s;
        s << "ambiguous: tile " << other.tile << " has " << other.fit.n_inliers << " inliers "
          << static_cast<int>((other.center_utm - c.center_utm).norm()) << " m away";
        why = s.str();
        break;
      }
  }
  return why;
}

LocalizeResult TileMatcher::global(const msg::Features& q, const std::optional<Eigen::Vector2d>& nadir_px,
                                   double focal_px, double tests) const {
  auto ranked = rank_tiles(q);
  if (ranking_ != "all" && static_cast<int>(ranked.size()) > o_.candidates) ranked.resize(o_.candidates);
  // The ranking looked at every tile: each is a test, verified or not.
  const double unverified = map_->size() - static_cast<double>(ranked.size());
  return verify(q, ranked, nadir_px, "global", focal_px, tests + unverified);
}

namespace {

// The focal length (pixels of `q`) for the nadir and altitude: the frame's own, else the option's.
double level_focal_px(const msg::Features& top, const msg::Features& q, double option_focal_px) {
  const double f = top.image.focal_px > 0 ? top.image.focal_px : option_focal_px;
  return f * q.scale;
}

// A frame point in the pixels of a pyramid level at `scale`.
std::optional<Eigen::Vector2d> at_level(const std::optional<Eigen::Vector2d>& px, double scale) {
  return px ? std::optional<Eigen::Vector2d>(*px * scale) : std::nullopt;
}

// The better of two results of one frame: a fix over none, then the stronger evidence.
bool better(const LocalizeResult& a, const LocalizeResult& b) {
  const bool ok_a = a.pose.status == msg::FixStatus::kOk, ok_b = b.pose.status == msg::FixStatus::kOk;
  if (ok_a != ok_b) return ok_a;
  if (a.log10_nfa != b.log10_nfa) return a.log10_nfa < b.log10_nfa;
  return a.pose.inliers > b.pose.inliers;
}

// Points `slot` at a frame for the length of a scope.
struct FrameScope {
  FrameScope(const msg::Image*& slot, const msg::Image* frame) : slot_(slot) { slot_ = frame; }
  ~FrameScope() { slot_ = nullptr; }
  const msg::Image*& slot_;
};

}  // namespace

LocalizeResult TileMatcher::localize_global(const msg::Features& q, const std::optional<Eigen::Vector2d>& nadir_px) {
  const FrameScope frame(frame_, &q.image);
  LocalizeResult best = global(q, nadir_px, level_focal_px(q, q, o_.focal_px), 0);
  double tests = best.candidates.size();
  for (const auto& l : q.levels) {
    LocalizeResult r = global(l, at_level(nadir_px, l.scale), level_focal_px(q, l, o_.focal_px), tests);
    tests += r.candidates.size();
    if (better(r, best)) best = std::move(r);
  }
  return best;
}

LocalizeResult TileMatcher::search(const msg::Features& q, const std::optional<PositionPrior>& p,
                                   const std::optional<Eigen::Vector2d>& nadir_px, double focal_px, double tests) {
  LocalizeResult r;
  const bool may_track = o_.mode != "global" && p.has_value();
  if (may_track) {
    const auto near = map_->tiles_near({p->east_m, p->north_m}, o_.track_radius_m + 3 * p->sigma_m);
    std::vector<std::pair<int, double>> tiles;
    for (int id : near) {
      if (static_cast<int>(tiles.size()) >= o_.track_max_tiles) break;
      tiles.emplace_back(id, 0.0);
    }
    r = verify(q, tiles, nadir_px, "tracking", focal_px, tests);
    if (r.search == "none") r.pose.reason = "no map tile within the tracking radius of the prior";
  }
  const bool tracked_ok = may_track && r.pose.status == msg::FixStatus::kOk;
  if (!tracked_ok) {
    if (o_.mode == "global" || (o_.mode == "recovery")) {
      r = global(q, nadir_px, focal_px, tests + r.candidates.size());
    } else if (!may_track) {
      r = LocalizeResult{};
      r.search = "none";
      r.pose.source = "tile_matcher";
      r.pose.status = msg::FixStatus::kLost;
      r.pose.reason = "tracking mode without a prior";
    }
  }
  return r;
}

LocalizeResult TileMatcher::localize(const msg::Features& q, double t_s, const std::optional<PositionPrior>& prior,
                                     const std::optional<Eigen::Vector2d>& nadir_px) {
  std::optional<PositionPrior> p = prior;
  if (!p && last_fix_) {
    p = last_fix_;
    p->sigma_m += o_.max_speed_mps * std::max(0.0, t_s - last_fix_t_);
  }
  // The frame itself and its pyramid levels (a scale search): the level of the last fix
  // first, then the others from the finest; the first fix ends the search (every level tried
  // counts in the NFA, so stopping early keeps the false-fix bound).
  const int n_levels = 1 + static_cast<int>(q.levels.size());
  const FrameScope frame(frame_, &q.image);
  std::vector<int> order{std::clamp(last_level_, 0, n_levels - 1)};
  for (int l = 0; l < n_levels; ++l)
    if (l != order.front()) order.push_back(l);
  LocalizeResult r;
  double tests = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const msg::Features& l = order[k] == 0 ? q : q.levels[order[k] - 1];
    LocalizeResult rl = search(l, p, at_level(nadir_px, l.scale), level_focal_px(q, l, o_.focal_px), tests);
    tests += rl.candidates.size();
    if (k == 0 || better(rl, r)) r = std::move(rl);
    if (r.pose.status == msg::FixStatus::kOk) {
      last_level_ = order[k];
      break;
    }
  }
  if (r.pose.status == msg::FixStatus::kOk) {
    const double sigma = std::sqrt(std::max(0.0, r.pose.covariance_enu.topLeftCorner<2, 2>().trace()));
    last_fix_ = PositionPrior{r.pose.east_m, r.pose.north_m, std::isfinite(sigma) ? sigma : 10.0};
    last_fix_t_ = t_s;
    failures_ = 0;
  } else if (++failures_ >= o_.lost_after) {
    last_fix_.reset();
  }
  return r;
}

}  // namespace skyfix
