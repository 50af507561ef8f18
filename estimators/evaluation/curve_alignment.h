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

#include <vector>

namespace skyfix {

struct CurveAlignmentOptions {
  int yaw_starts = 24;
  double trim = 0.9;  // fraction of the points that drive each ICP step
  int iterations = 60;
  int sample = 1500;  // points used while searching (all in the last fit)
  bool scale = true;  // similarity (else rigid)
};

struct CurveAlignment {
  bool ok = false;
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();  // reference <- points
  double scale = 1;
  std::vector<double> distances_m;  // per point, to the reference polyline
  double median_m = NAN, mean_m = NAN, p90_m = NAN, max_m = NAN;
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return (transform * p.homogeneous()).head<3>(); }
};

CurveAlignment align_to_curve(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& curve,
                              const Eigen::Vector3d& up, const CurveAlignmentOptions& o = {});

// Distance from p to the polyline through `curve` (exact, every segment).
double distance_to_polyline(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& curve);

}  // namespace skyfix
