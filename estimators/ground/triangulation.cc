#include "skyfix/estimators/ground/triangulation.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace skyfix {
namespace {

// Reprojection error of one view, in units of its sigma (numeric derivatives: the camera
// models are not templated).
struct Reprojection {
  const TriangulationView* v;
  bool operator()(const double* x, double* r) const {
    const Eigen::Vector3d p = v->q_world_camera.inverse() * (Eigen::Vector3d(x[0], x[1], x[2]) - v->centre);
    const auto px = v->camera->project(p);
    if (!px) return false;
    r[0] = (px->x() - v->pixel.x()) / v->sigma_px;
    r[1] = (px->y() - v->pixel.y()) / v->sigma_px;
    return true;
  }
};

}  // namespace

TriangulatedPoint triangulate(const std::vector<TriangulationView>& views, const TriangulationOptions& o) {
  TriangulatedPoint t;
  if (views.size() < 2) {
    t.why = "seen by " + std::to_string(views.size()) + " camera(s), two are needed";
    return t;
  }
  // Linear: minimise sum |(I - d d^T)(X - C)|^2 over the rays (C, d).
  std::vector<Eigen::Vector3d> dirs;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& v : views) {
    const Eigen::Vector3d d = (v.q_world_camera * v.camera->unproject(v.pixel)).normalized();
    dirs.push_back(d);
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    b += P * v.centre;
  }
  for (std::size_t i = 0; i < dirs.size(); ++i)
    for (std::size_t j = i + 1; j < dirs.size(); ++j)
      t.max_ray_angle_deg =
          std::max(t.max_ray_angle_deg, std::acos(std::clamp(dirs[i].dot(dirs[j]), -1.0, 1.0)) * 180 / M_PI);
  if (t.max_ray_angle_deg < o.min_ray_angle_deg) {
    t.why = "the rays are within " + std::to_string(t.max_ray_angle_deg) + " deg of parallel (min_ray_angle_deg " +
            std::to_string(o.min_ray_angle_deg) + "): the depth is not fixed";
    return t;
  }
  Eigen::Vector3d x = A.ldlt().solve(b);
  if (!x.allFinite()) {
    t.why = "the rays do not meet (a camera's pose or ray is not finite)";
    return t;
  }
  for (std::size_t i = 0; i < views.size(); ++i)
    if (dirs[i].dot(x - views[i].centre) <= 0) {
      t.why = "the rays meet behind camera " + std::to_string(i);
      return t;
    }

  ceres::Problem problem;
  for (const auto& v : views)
    problem.AddResidualBlock(new ceres::NumericDiffCostFunction<Reprojection, ceres::CENTRAL, 2, 3>(new Reprojection{&v}),
                             nullptr, x.data());
  if (o.refine) {
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.logging_type = ceres::SILENT;
    so.max_num_iterations = 50;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!summary.IsSolutionUsable()) {
      t.why = "refinement failed: " + summary.message;
      return t;
    }
  }
  double cost = 0;
  std::vector<double> residuals;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, &residuals, nullptr, nullptr);
  // A point the lens model cannot project (its sentinel error is 1e302) or a wild one: no
  // covariance is defined there (and Eigen's SVD does not survive it).
  if (!x.allFinite() || !std::all_of(residuals.begin(), residuals.end(), [](double r) { return std::abs(r) < 1e8; })) {
    t.why = "the point does not project into every camera (reprojection error not finite)";
    return t;
  }
  double sum2 = 0;
  for (std::size_t i = 0; i < views.size(); ++i)
    sum2 += (std::pow(residuals[2 * i], 2) + std::pow(residuals[2 * i + 1], 2)) * std::pow(views[i].sigma_px, 2);
  t.reprojection_rms_px = std::sqrt(sum2 / double(views.size()));

  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{x.data(), x.data()}};
  if (!cov.Compute(blocks, &problem)) {
    t.why = "no covariance: the point is not constrained";
    return t;
  }
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> C;
  cov.GetCovarianceBlock(x.data(), x.data(), C.data());
  t.covariance = C;
  t.position = x;
  t.ok = true;
  return t;
}

}  // namespace skyfix
