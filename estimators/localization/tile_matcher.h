// Map localization: where is this frame on the map? Global search (the kidnapped case),
// tracking near a prior, and recovery (tracking that falls back to global search).
//
//   TileMatcher m(db, TileMatcherOptions{});          // mode "recovery"
//   LocalizeResult r = m.localize(features, t_s);     // features of one camera frame
//   if (r.pose.status == msg::FixStatus::kOk) ... r.pose.lat_deg, r.pose.heading_deg
//
// Global search ranks tiles, then verifies the best `candidates`. The ranking (`retrieval`) is
// the map's global codes when it has them (a tile database: one compact VLAD code per tile,
// global_index.h, so a map larger than memory is searched without reading its tiles), or a
// retrieval vote (every query descriptor's nearest map descriptors, in one FLANN index over
// all tiles, vote for their tiles; each tile's score is its votes minus the votes it would get
// by chance for its share of the map's descriptors). Each tile verified goes through descriptor matching (ratio test), the outlier
// filter (RANSAC, FGM, or FGM then RANSAC; RANSAC also tries a similarity from every single
// match while no model of the frame is clear: single_match_search) and a homography. Maps of at most
// `exhaustive_tiles` tiles are verified in full, without the vote.
//
// A fix must pass every gate, or it is `rejected` with the reason:
//   inliers >= min_inliers; the a contrario test (NFA <= expected_false_fixes); det > 0 (no mirror image); anisotropy (ratio of the singular
//   values of the homography's Jacobian at the frame centre) <= max_anisotropy; scale (map
//   pixels per frame pixel) in [min_scale, max_scale], and within scale_tolerance of the expected
//   scale when the frame's ground resolution is known (Image::gsd_m); perspective (how far the projective
//   divisor strays from 1 over the frame's corners) <= max_perspective; and no other place on
//   the map with ambiguity_ratio x as many inliers (repetitive texture).
// A model that fails the a contrario test alone (every other gate passes) is kept by the dense
// check when the frame's pixels and the tile's image are there: the frame's gradient
// orientations must line up with the map's at the model, by a margin of dense_min_margin over
// every other placement within dense_search_px, and no more than dense_max_shift_px from it
// (gradient_alignment.h; docs/localization.md). A fix that passes the a contrario test
// narrowly (NFA within 1e3 of the bound) is rejected when that margin is below dense_veto_margin.
// Frames with no tile to verify, or no model, are `lost`.
//
// The pose is that of the frame centre (or of `nadir_px` when the caller knows where the
// nadir is in the frame): UTM and lat/lon; heading = the compass bearing of the frame's up
// direction (true north: the grid bearing plus the meridian convergence); altitude above
// ground = focal_px x metres per frame pixel (when focal_px is set); pitch and roll of a
// vehicle whose camera looks down with image up = forward, from the camera pose that the
// frame -> ground homography implies (plane_pose.h; when focal_px is set); covariance = the
// homography fit's covariance at that point (mapped_point_covariance), in metres.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/flann.hpp>

#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/vision.h"
#include "skyfix/estimators/fgm/fgm.h"
#include "skyfix/estimators/geometry/gradient_alignment.h"
#include "skyfix/estimators/geometry/robust_fit.h"
#include "skyfix/estimators/localization/map_database.h"
#include "skyfix/estimators/localization/tile_map.h"
#include "skyfix/estimators/matching/matching_stages.h"
#include "skyfix/estimators/matching/matcher.h"
#include "skyfix/sensors/map/dem.h"

namespace skyfix {

// The map accuracy assumed when neither the options nor the database state one: NAIP's 6 m
// at 95%, a typical orthophoto's.
constexpr double kDefaultMapSigmaM = 2.5;

struct TileMatcherOptions {
  std::string mode = "recovery";
  // matching
  std::string matcher = "bf";
  double ratio = 0.95;
  bool mutual = false;
  // outlier rejection and model
  std::string filter = "ransac";
  std::string fit_method = "ransac";
  std::string fit_model = "similarity";
  bool single_match_search = true;
  bool refine_homography = true;
  std::string refine_method = "usac_magsac";
  double refine_significance = 1e-4;
  double threshold_px = 4.0;
  int guided_rounds = 2;
  double guided_radius_px = 12;
  double guided_ratio = 0.9;
  int fgm_group_size = 24, fgm_rings = 3, fgm_sectors = 8, fgm_references = 4, fgm_min_agreeing = 6, fgm_passes = 3;
  // search
  std::string retrieval = "auto";
  int candidates = 6;
  int exhaustive_tiles = 12;
  int vote_neighbours = 4;
  double track_radius_m = 100;
  double max_speed_mps = 30;
  int track_max_tiles = 4;
  int track_accept_inliers = 40;
  int lost_after = 3;
  // gates
  double expected_false_fixes = 1e-3;
  bool dense_check = true;
  double dense_min_margin = 5;
  double dense_max_shift_px = 2;
  double dense_veto_margin = 2;
  int dense_search_px = 48;
  int min_inliers = 6;
  double max_anisotropy = 1.6;
  double min_scale = 0.1, max_scale = 10.0;
  double scale_tolerance = 1.5;
  double max_perspective = 0.3;
  double ambiguity_ratio = 0.8;
  double ambiguity_distance_m = 50;
  // pose
  double focal_px = 0;
  double ground_alt_m = std::numeric_limits<double>::quiet_NaN();
  double ground_sigma_m = 10;
  std::filesystem::path dem;
  std::string dem_datum = "auto";
  double dem_geoid_height_m = std::numeric_limits<double>::quiet_NaN();
  double dem_sigma_m = 5;
  double map_sigma_m = -1;  // < 0: the map's (MapDatabase::map_sigma_m), else kDefaultMapSigmaM
  double altitude_sigma_rel = 0.03;

  template <class O>
  static void declare_fields(Schema<O>& s);
  static void declare(Schema<TileMatcherOptions>& s) { declare_fields(s); }
  MatcherOptions matcher_options() const;
  RobustFitOptions fit_options() const;
  FgmOptions fgm_options() const;
};

// A prior position for tracking: UTM (the database's zone) and its 1-sigma radius.
struct PositionPrior {
  double east_m = 0, north_m = 0;
  double sigma_m = 0;
};

struct CandidateResult {
  int tile = -1;
  double vote = 0;
  int matches = 0;
  FitResult fit;
  double log10_nfa = INFINITY;  // a contrario: false alarms expected of this model for one test
  Eigen::Vector2d center_utm = Eigen::Vector2d::Constant(NAN);
};

struct LocalizeResult {
  msg::PoseEstimate pose;
  std::string search;  // "global", "tracking" or "none"
  int tile = -1;       // the tile the pose came from (-1: none)
  std::vector<cv::DMatch> matches;          // query -> that tile
  std::vector<unsigned char> inlier_mask;   // per match
  cv::Matx33d H = cv::Matx33d::eye();       // query px -> tile px (query px of the chosen level)
  std::vector<CandidateResult> candidates;  // every tile verified, in search order
  std::shared_ptr<const MapTile> map_tile;  // the tile of `tile` (its features and pixels, for pictures)
  double scale = 1;                         // the pyramid level matched (its px per frame px)
  double log10_nfa = INFINITY;              // a contrario NFA of the fix, over every test of the frame
  GradientAlignment dense;                  // the dense check, when it ran (dense.ok; see dense_check)
  // The camera's orientation from the homography (UTM grid ENU <- camera; geometry/plane_pose.h),
  // when the focal length is known. pose.pitch_deg/roll_deg are the vehicle's under
  // downward_camera_mount().
  std::optional<Eigen::Quaterniond> q_world_camera;
};

// Stages in place of the built-in descriptor matcher and outlier filter (estimators/matching/
// matching_stages.h: any node type whose contract fits, e.g. a bench's plugin cell). An empty
// function keeps the built-in (`matcher`, `filter`). One match per map feature, guided
// matching, the homography refinement, the gates and the a contrario test apply after them
// as after the built-ins.
struct TileMatcherStages {
  MatchFn match;
  FilterFn filter;
};

class TileMatcher {
 public:
  // A map opened from a tile database (MapStore) or built in memory (in_memory_map).
  TileMatcher(std::shared_ptr<const TileMap> map, const TileMatcherOptions& o, TileMatcherStages stages = {});
  TileMatcher(std::shared_ptr<const MapDatabase> db, const TileMatcherOptions& o, TileMatcherStages stages = {});
  ~TileMatcher();

  // Localizes one frame. `prior` (from another estimator) is used for tracking; without one,
  // tracking uses this matcher's own last fix, its radius grown by max_speed_mps since then.
  // `nadir_px` moves the reported point from the frame centre to the nadir.
  LocalizeResult localize(const msg::Features& query, double t_s, const std::optional<PositionPrior>& prior = {},
                          const std::optional<Eigen::Vector2d>& nadir_px = {});

  // Global search only, no state (the kidnapped case, for benchmarks).
  LocalizeResult localize_global(const msg::Features& query, const std::optional<Eigen::Vector2d>& nadir_px = {});

  const TileMap& map() const { return *map_; }
  const Dem* dem() const { return dem_.get(); }
  // The map accuracy in every fix's covariance: the options', the database's, or the default.
  double map_sigma_m() const { return map_sigma_m_; }
  // Tiles ranked for a global search, best first: by the global codes (their best
  // max(candidates, `at_least`)), or by the retrieval vote, or all tiles when the map is small
  // (retrieval, exhaustive_tiles).
  std::vector<std::pair<int, double>> rank_tiles(const msg::Features& query, int at_least = 0) const;
  // How tiles are ranked for this map: "codes", "vote" or "all".
  const std::string& ranking() const { return ranking_; }

 private:
  // `tests`: hypotheses tried for this frame before these tiles (pyramid levels), for the NFA.
  LocalizeResult verify(const msg::Features& query, const std::vector<std::pair<int, double>>& tiles,
                        const std::optional<Eigen::Vector2d>& nadir_px, const char* search, double focal_px,
                        double tests) const;
  // verify's steps (tile_matcher.cc).
  int verify_candidates(const msg::Features& query, const std::vector<std::pair<int, double>>& tiles,
                        const char* search, LocalizeResult& r, std::vector<std::shared_ptr<const MapTile>>& read,
                        std::vector<cv::DMatch>& best_matches) const;
  void locate_fix(const msg::Features& query, const CandidateResult& c, const MapTile& t,
                  const std::optional<Eigen::Vector2d>& nadir_px, double focal_px, LocalizeResult& r) const;
  std::string judge_fix(const msg::Features& query, const CandidateResult& c, const MapTile& t, LocalizeResult& r,
                        std::string& kept_by) const;
  // One pyramid level: tracking near the prior and/or global search, by mode. No state change.
  LocalizeResult search(const msg::Features& query, const std::optional<PositionPrior>& prior,
                        const std::optional<Eigen::Vector2d>& nadir_px, double focal_px, double tests);
  LocalizeResult global(const msg::Features& query, const std::optional<Eigen::Vector2d>& nadir_px, double focal_px,
                        double tests) const;
  void check_features(const msg::Features& q) const;  // throws Error on a feature kind the map lacks
  // `settled`: another tile of this frame already has a clear model (track_accept_inliers), so
  // the single-match search is not run on this one.
  CandidateResult verify_tile(const msg::Features& query, const MapTile& tile, std::vector<cv::DMatch>& matches,
                              bool settled = false) const;
  void build_vote_index();

  std::shared_ptr<const TileMap> map_;
  std::string ranking_ = "all";
  TileMatcherOptions o_;
  TileMatcherStages stages_;
  double map_sigma_m_ = kDefaultMapSigmaM;
  std::shared_ptr<const Dem> dem_;  // the ground, when `dem` is set
  mutable std::atomic<int> dem_misses_{0};  // fixes the DEM did not cover (warned once)
  // Over a DEM: the camera's pose from the matches lifted to the ground (terrain_pose.h), the
  // fix's point, height and attitude from it. False when it cannot be had (the plane model stands).
  bool locate_on_dem(const msg::Features& q, const MapTile& t, const CandidateResult& c,
                     const std::optional<Eigen::Vector2d>& nadir_px, double focal_px, const Eigen::Vector2d& en,
                     const Eigen::Vector3d& plane_centre, const Eigen::Quaterniond& plane_q, LocalizeResult& r) const;
  // The ground under a UTM point and its 1-sigma: the DEM's, the tile's (a reference view), or
  // ground_alt_m's; nullopt when unknown.
  struct Ground {
    double height, sigma;
    const char* source;  // msg::PoseEstimate::ground_source
  };
  std::optional<Ground> ground_at(const MapTile& t, const Eigen::Vector2d& en) const;
  // Retrieval index over every tile's descriptors (built when the map has more than
  // exhaustive_tiles tiles).
  cv::Mat all_descriptors_;
  std::vector<int> row_tile_;
  std::vector<int> tile_features_;  // per tile id, for the vote's chance share
  std::unique_ptr<cv::flann::Index> index_;
  // Tracking state: the last ok fix.
  std::optional<PositionPrior> last_fix_;
  double last_fix_t_ = 0;
  int failures_ = 0;
  int last_level_ = 0;  // the pyramid level of the last fix
  const msg::Image* frame_ = nullptr;  // the frame being localized (its pixels, for the dense check)
};

// Where the nadir (the ground point straight below the camera) is in a frame, for a camera
// with intrinsics fx, fy, cx, cy and orientation q_world_camera (ENU <- camera: x right,
// y down, z optical axis). nullopt when the camera looks up or sideways past the horizon.
std::optional<Eigen::Vector2d> nadir_pixel(const Eigen::Quaterniond& q_world_camera, double fx, double fy, double cx,
                                           double cy);

// The centre of a frame of `size`, in pixel-centre coordinates.
inline Eigen::Vector2d frame_centre(cv::Size size) { return {(size.width - 1) / 2.0, (size.height - 1) / 2.0}; }

// Where a homography puts a point, and its Jacobian there (2x2).
Eigen::Vector2d apply_homography(const cv::Matx33d& H, const Eigen::Vector2d& p, Eigen::Matrix2d* jacobian = nullptr);

// One piece on purpose: a list of declarations, one per option in the struct's order, that a
// reader scans for a name; splitting it would only scatter the list.
template <class O>
void TileMatcherOptions::declare_fields(Schema<O>& s) {
  using T = TileMatcherOptions;
  s.template param<std::string>("mode", &T::mode)
      .choices({"global", "tracking", "recovery"})
      .doc("global: search the whole map every frame; tracking: only near the prior; recovery: tracking, "
           "falling back to global search when it fails");
  s.template param<std::string>("matcher", &T::matcher).choices({"bf", "flann"}).doc("descriptor matcher");
  s.template param<double>("ratio", &T::ratio).range(0.1, 1).doc("Lowe's ratio test (1: off)");
  s.template param<bool>("mutual", &T::mutual).doc("keep only mutual best matches");
  s.template param<std::string>("filter", &T::filter)
      .choices({"ransac", "fgm", "fgm+ransac"})
      .doc("outlier rejection: a robust fit (fit_method), FGM with a least-median fit, or FGM then the robust fit");
  s.template param<std::string>("fit_method", &T::fit_method)
      .choices({"ransac", "rho", "lmeds", "usac_default", "usac_magsac", "usac_accurate"})
      .doc("robust homography estimator");
  s.template param<std::string>("fit_model", &T::fit_model)
      .choices({"homography", "affine", "similarity"})
      .doc("model searched for frame -> tile: similarity (2-point samples, robust to heavy outliers), affine, homography");
  s.template param<bool>("single_match_search", &T::single_match_search)
      .doc("with filter ransac and the similarity model, also hypothesise a model from every single match (its "
           "keypoints' scale and orientation) and keep it when it explains more matches: finds the model where few "
           "matches are right (geometry/single_match_fit.h); runs when neither RANSAC's model nor another tile's "
           "of the frame has track_accept_inliers inliers");
  s.template param<bool>("refine_homography", &T::refine_homography)
      .doc("after the search, fit a homography to the inliers (tilted frames); see refine_significance");
  s.template param<std::string>("refine_method", &T::refine_method)
      .choices({"ransac", "rho", "lmeds", "usac_default", "usac_magsac", "usac_accurate"})
      .doc("estimator of that homography");
  s.template param<double>("refine_significance", &T::refine_significance)
      .range(0, 1)
      .doc("that homography replaces the similarity when the frame centre lies inside its inliers' convex hull, "
           "or, beyond them, when an F-test rejects the similarity at this level (1: whenever it fits better; "
           "0: never beyond the hull)");
  s.template param<double>("threshold_px", &T::threshold_px).range(0.1, 50).unit("px").doc("inlier threshold (map tile pixels)");
  s.template param<int>("guided_rounds", &T::guided_rounds)
      .range(0, 10)
      .doc("rounds of guided matching after the first model (0: off): features are matched again near where the model puts them");
  s.template param<double>("guided_radius_px", &T::guided_radius_px).range(0.5, 200).unit("px").doc("guided matching search radius");
  s.template param<double>("guided_ratio", &T::guided_ratio).range(0.1, 1).doc("guided matching ratio test among the candidates in the radius");
  s.template param<int>("fgm_group_size", &T::fgm_group_size).range(3, 256).doc("FGM K (docs/fgm.md)");
  s.template param<int>("fgm_rings", &T::fgm_rings).range(1, 16).doc("FGM M");
  s.template param<int>("fgm_sectors", &T::fgm_sectors).range(1, 64).doc("FGM L");
  s.template param<int>("fgm_references", &T::fgm_references).range(1, 64).doc("FGM R");
  s.template param<int>("fgm_min_agreeing", &T::fgm_min_agreeing).range(1, 256).doc("FGM agreeing members to keep a match");
  s.template param<int>("fgm_passes", &T::fgm_passes).range(1, 10).doc("FGM passes");
  s.template param<std::string>("retrieval", &T::retrieval)
      .choices({"auto", "codes", "vote"})
      .doc("how a global search ranks tiles: codes (the map's compact global codes: a tile database, read without "
           "loading its tiles; docs/maps.md), vote (every frame descriptor's nearest map descriptors vote: needs every "
           "tile's descriptors in memory), auto (codes when the map has them, else vote)");
  s.template param<int>("candidates", &T::candidates).range(1, 10000).doc("tiles verified per global search");
  s.template param<int>("exhaustive_tiles", &T::exhaustive_tiles)
      .range(0, 100000)
      .doc("maps with at most this many tiles are verified in full (no retrieval vote)");
  s.template param<int>("vote_neighbours", &T::vote_neighbours).range(1, 64).doc("map descriptors each query descriptor votes with");
  s.template param<double>("track_radius_m", &T::track_radius_m)
      .range(0, 1e6)
      .unit("m")
      .doc("tracking searches tiles within this of the prior, plus 3 sigma of the prior");
  s.template param<double>("max_speed_mps", &T::max_speed_mps).range(0, 1000).unit("m/s").doc("grows the own-fix prior's radius with time");
  s.template param<int>("track_max_tiles", &T::track_max_tiles).range(1, 1000).doc("tiles verified per tracking search");
  s.template param<int>("track_accept_inliers", &T::track_accept_inliers)
      .range(4, 100000)
      .doc("tracking stops verifying further tiles once one gives this many inliers");
  s.template param<int>("lost_after", &T::lost_after).range(1, 1000).doc("failed frames before the own-fix prior is dropped");
  s.template param<double>("expected_false_fixes", &T::expected_false_fixes)
      .range(1e-30, 1)
      .doc("gate (a contrario): a fix is kept when fewer than this many false fixes per frame are expected of "
           "random matches as good as its own (NFA over every tile and pyramid level tried, every tile of the "
           "map for a ranked global search; docs/localization.md)");
  s.template param<bool>("dense_check", &T::dense_check)
      .doc("a model the matches alone leave in doubt (only the a contrario test failed) is kept when the frame's "
           "gradient orientations line up with the map's there (needs the frame's pixels and the tiles' images; "
           "docs/localization.md)");
  s.template param<double>("dense_min_margin", &T::dense_min_margin)
      .range(0, 1000)
      .doc("dense check: the alignment at the model must beat the best placement more than 6 px from it by this "
           "many standard deviations of the placements' scores (a look-alike or a lone straight edge does not)");
  s.template param<double>("dense_max_shift_px", &T::dense_max_shift_px)
      .range(0, 100)
      .unit("px")
      .doc("dense check: and lie within this of where the model puts the frame (frame px of the level matched)");
  s.template param<double>("dense_veto_margin", &T::dense_veto_margin)
      .range(0, 1000)
      .doc("dense check: a fix the a contrario test passes narrowly (NFA within 1e3 of expected_false_fixes) is "
           "rejected when its alignment margin is below this (the pixels contradict the matches; 0: never)");
  s.template param<int>("dense_search_px", &T::dense_search_px)
      .range(4, 500)
      .unit("px")
      .doc("dense check: shifts tried each way (frame px), the null the peak is judged against");
  s.template param<int>("min_inliers", &T::min_inliers)
      .range(5, 100000)
      .doc("gate: fewest inliers for a fix, a floor under the a contrario test (at 6 the fix's covariance has 4 "
           "residual degrees of freedom: 2 per inlier, less the homography's 8)");
  s.template param<double>("max_anisotropy", &T::max_anisotropy).range(1, 100).doc("gate: largest singular-value ratio of the local map");
  s.template param<double>("min_scale", &T::min_scale).range(0.001, 1000).doc("gate: fewest map pixels per frame pixel");
  s.template param<double>("max_scale", &T::max_scale).range(0.001, 1000).doc("gate: most map pixels per frame pixel");
  s.template param<double>("scale_tolerance", &T::scale_tolerance)
      .range(1, 100)
      .doc("gate: when the frame's ground resolution is known (ground_scale), its scale on the map must be within "
           "this factor of the expected one (height, focal length and terrain errors; a collapsed model is not)");
  s.template param<double>("max_perspective", &T::max_perspective).range(0, 10).doc("gate: largest |w - 1| over the frame corners");
  s.template param<double>("ambiguity_ratio", &T::ambiguity_ratio)
      .range(0, 1)
      .doc("gate: reject when another place has this share of the best inliers (1: off)");
  s.template param<double>("ambiguity_distance_m", &T::ambiguity_distance_m).range(0, 1e6).unit("m").doc("what counts as another place");
  s.template param<double>("focal_px", &T::focal_px)
      .range(0, 1e6)
      .unit("px")
      .doc("camera focal length for altitude from scale and the nadir, when the frames carry none (EXIF, rig, "
           "ground_scale set it; 0: no altitude)");
  s.template param<double>("ground_alt_m", &T::ground_alt_m)
      .range(-1000, 10000)
      .unit("m")
      .doc("ellipsoidal (WGS84) height of the ground where neither a DEM nor the map (reference views) gives it: "
           "alt_m = this + the height above ground. NaN: unknown (the fix reports agl_m, and alt_m is NaN; the "
           "fusion learns the ground from GNSS and the barometer)");
  s.template param<double>("ground_sigma_m", &T::ground_sigma_m)
      .range(0, 10000)
      .unit("m")
      .doc("1-sigma of ground_alt_m and of reference views' ground heights (the fusion flags a stated ground that "
           "GNSS and the barometer contradict beyond it)");
  declare_dem_fields(s);
  s.template param<double>("map_sigma_m", &T::map_sigma_m)
      .range(-1, 1000)
      .unit("m")
      .doc("1-sigma absolute horizontal accuracy of the map, added to every fix's covariance (NAIP: 6 m at 95% = "
           "2.45 m; 0 for an exact map such as the simulator's world). -1: the database's own (`db build "
           "--map-sigma-m`), else 2.5 m");
  s.template param<double>("altitude_sigma_rel", &T::altitude_sigma_rel)
      .range(0, 1)
      .doc("1-sigma of the altitude from scale, as a fraction of the height above ground (focal length error, "
           "relief, tilt): the fix's vertical variance");
}

}  // namespace skyfix
