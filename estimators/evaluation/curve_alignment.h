// A trajectory with no time stamps against a reference track with none either (the RTK track of
// drone-tracking dataset 3 is ordered positions only): the similarity transform that puts the
// points on the reference curve, found without correspondences, and each point's distance to
// the curve after it.
//
//   CurveAlignment a = align_to_curve(reconstruction, rtk, up);   // up: the points' vertical
//   a.median_m, a.p90_m, a.transform * p
//
// Method: the points are turned so that `up` is the reference's +z (ENU), then an ICP with a
// similarity (Umeyama) against the nearest points of the reference polyline (segments, not
// vertices, so the track's sample spacing adds no error), trimmed to the closest `trim` of the
// points. It starts from `yaw_starts` headings and three scales around the ratio of the two
// horizontal spreads, and keeps the best trimmed fit. The distance measures the error across
// the track only: a point displaced along the curve is not seen. Without time stamps, that is
// what can be measured.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <string>
#include <vector>

namespace skyfix {

struct CurveAlignmentOptions {
  int yaw_starts = 24;
  double trim = 0.9;  // fraction of the points that drive each ICP step
  int iterations = 60;
  int sample = 1500;  // points used while searching (all in the last fit)
  bool scale = true;  // similarity (else rigid)
  // Refusals (CurveAlignment::why): a scale outside [min_scale, max_scale]; the aligned points'
  // spread (median distance from their median point, so that the bulk counts, not a few wild
  // points) below collapse_ratio of the curve's (the ICP ended on a single point), or outside
  // [min_extent_ratio, max_extent_ratio] of it. The ICP's scale is held within a factor 3 of the
  // ratio of the two (robust, horizontal) spreads.
  double min_scale = 0, max_scale = INFINITY;
  double collapse_ratio = 0.01;
  double min_extent_ratio = 0.1, max_extent_ratio = 10;
  // align_in_time: the curve's samples more than max_gap_s apart are a gap; a point's time on
  // the track within time_inlier_s of the clock map agrees with it.
  double max_gap_s = 1.0;
  double time_inlier_s = 1.0;
};

struct CurveAlignment {
  bool ok = false;
  std::string why;  // when not ok: which refusal (the figures below are still filled in)
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();  // reference <- points
  double scale = 1;
  std::vector<double> distances_m;  // per point, to the reference polyline
  double median_m = NAN, mean_m = NAN, p90_m = NAN, max_m = NAN;
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return (transform * p.homogeneous()).head<3>(); }
};

// The same reconstruction against a track with time stamps: the error at the same time, the
// stricter measure (a point displaced along the track is seen). The two clocks are related by
// tau = rate t + offset_s, found from where `start` (align_to_curve) puts each point on the
// track (RANSAC over pairs, rate within 10 % of 1, then least squares), then a similarity on the
// points at the same time (trimmed as the ICP), the offset searched again +-0.5 s, three times.
struct TimedAlignment {
  bool ok = false;
  std::string why;
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();  // track <- points
  double scale = 1, rate = 1, offset_s = 0;
  std::vector<double> errors_m;  // per point; NaN outside the track's times or across a gap
  int matched = 0;
  double median_m = NAN, mean_m = NAN, p90_m = NAN, max_m = NAN;
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return (transform * p.homogeneous()).head<3>(); }
};

TimedAlignment align_in_time(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& times_s,
                             const std::vector<Eigen::Vector3d>& curve, const std::vector<double>& curve_times_s,
                             const CurveAlignment& start, const CurveAlignmentOptions& o = {});

// Which refusal of CurveAlignmentOptions the aligned points meet; "" when none.
std::string degenerate_alignment(const std::vector<Eigen::Vector3d>& aligned, const std::vector<Eigen::Vector3d>& curve,
                                 double scale, const CurveAlignmentOptions& o);

CurveAlignment align_to_curve(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& curve,
                              const Eigen::Vector3d& up, const CurveAlignmentOptions& o = {});

// Distance from p to the polyline through `curve` (exact, every segment).
double distance_to_polyline(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& curve);

}  // namespace skyfix
