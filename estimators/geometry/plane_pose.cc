#include "skyfix/estimators/geometry/plane_pose.h"

#include <Eigen/LU>
#include <Eigen/SVD>

#include <cmath>

namespace skyfix {

namespace {
Eigen::Matrix3d intrinsics(double fx, double fy, double cx, double cy) {
  Eigen::Matrix3d K;
  K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return K;
}
}  // namespace

std::optional<PlanePose> pose_from_plane_homography(const Eigen::Matrix3d& image_to_plane, double fx, double fy,
                                                    double cx, double cy) {
  if (!(fx > 0 && fy > 0) || !image_to_plane.allFinite()) return std::nullopt;
  Eigen::FullPivLU<Eigen::Matrix3d> lu(image_to_plane);
  if (!lu.isInvertible()) return std::nullopt;
  const Eigen::Matrix3d B = intrinsics(fx, fy, cx, cy).inverse() * lu.inverse();
  const double n1 = B.col(0).norm(), n2 = B.col(1).norm();
  if (!(n1 > 0 && n2 > 0)) return std::nullopt;
  // The sign of lambda turns the camera half a turn about its axis and mirrors its centre in
  // the plane: the one with the camera above the plane.
  const double lambda = 2 / (n1 + n2);
  const Eigen::Vector3d r1 = lambda * B.col(0), r2 = lambda * B.col(1), t = lambda * B.col(2);
  // centre z = -(R^T t).z = -(r1 x r2) . t for R = [r1 r2 r1 x r2]
  const double s = r1.cross(r2).dot(t) > 0 ? -1 : 1;
  Eigen::Matrix3d R;
  R << s * r1, s * r2, r1.cross(r2);  // (s r1) x (s r2) = r1 x r2
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) return std::nullopt;
  PlanePose p;
  p.q_world_camera = Eigen::Quaterniond(R.transpose()).normalized();
  p.centre = -R.transpose() * (s * t);
  p.column_ratio = n1 / n2;
  p.orthogonality = std::abs(B.col(0).dot(B.col(1))) / (n1 * n2);
  return p;
}

Eigen::Matrix3d plane_homography_of_pose(const Eigen::Quaterniond& q_world_camera, const Eigen::Vector3d& centre,
                                         double fx, double fy, double cx, double cy) {
  const Eigen::Matrix3d R = q_world_camera.toRotationMatrix().transpose();  // camera <- world
  const Eigen::Vector3d t = -R * centre;
  Eigen::Matrix3d P;
  P << R.col(0), R.col(1), t;
  return (intrinsics(fx, fy, cx, cy) * P).inverse();
}

}  // namespace skyfix
