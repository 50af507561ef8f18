#include "skyfix/estimators/geometry/plane_pose.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <cstdio>
#include <random>

#include "skyfix/core/geo/frames.h"
#include "skyfix/sensors/camera/camera_model.h"

namespace skyfix {
namespace {

// A vehicle at yaw/pitch/roll with a downward camera (image up = forward).
Eigen::Quaterniond camera_of(double yaw, double pitch, double roll) {
  return geo::attitude_from_ypr_deg(yaw, pitch, roll) * downward_camera_mount();
}

double angle_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b) * 180 / M_PI;
}

TEST(PlanePose, RecoversThePoseOfAnExactHomographyAtAnyScale) {
  const double fx = 900, fy = 905, cx = 640, cy = 360;
  struct Case {
    double yaw, pitch, roll;
    Eigen::Vector3d centre;
  };
  for (const Case& c : {Case{0, 0, 0, {0, 0, 100}}, Case{137, 8, -5, {12, -30, 4}}, Case{-60, -20, 15, {5, 5, 2000}},
                        Case{250, 3, 30, {-400, 90, 60}}}) {
    const Eigen::Quaterniond q = camera_of(c.yaw, c.pitch, c.roll);
    const Eigen::Matrix3d M = plane_homography_of_pose(q, c.centre, fx, fy, cx, cy);
    for (double s : {1.0, -3.0, 1e-4}) {  // a homography is defined up to scale and sign
      const auto p = pose_from_plane_homography(s * M, fx, fy, cx, cy);
      ASSERT_TRUE(p);
      EXPECT_LT(angle_deg(p->q_world_camera, q), 1e-6) << c.yaw << " " << c.pitch << " " << c.roll;
      EXPECT_LT((p->centre - c.centre).norm(), 1e-6 * c.centre.norm());
      EXPECT_NEAR(p->column_ratio, 1, 1e-9);
      EXPECT_NEAR(p->orthogonality, 0, 1e-9);
      const Eigen::Vector3d ypr = geo::ypr_deg_from_attitude(p->q_world_camera * downward_camera_mount().conjugate());
      EXPECT_NEAR(ypr.y(), c.pitch, 1e-6);
      EXPECT_NEAR(ypr.z(), c.roll, 1e-6);
    }
  }
}

TEST(PlanePose, RefusesASingularMatrixOrNoFocalLength) {
  EXPECT_FALSE(pose_from_plane_homography(Eigen::Matrix3d::Zero(), 900, 900, 640, 360));
  EXPECT_FALSE(pose_from_plane_homography(Eigen::Matrix3d::Identity(), 0, 900, 640, 360));
}

// The tilt is seen through the homography's perspective part, so noise costs a narrow lens
// more: from 300 matched points with 0.5 px noise, a fraction of a degree either way.
TEST(PlanePose, TiltFromNoisyPointsIsWithinAFractionOfADegree) {
  auto tilt_error = [](double focal, double height) {
    const double cx = 639.5, cy = 359.5;
    const Eigen::Quaterniond q = camera_of(40, 6, -4);
    const Eigen::Vector3d C(3, -2, height);
    const Eigen::Matrix3d M = plane_homography_of_pose(q, C, focal, focal, cx, cy);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> ux(0, 1279), uy(0, 719);
    std::normal_distribution<double> noise(0, 0.5);
    std::vector<cv::Point2d> img, ground;
    for (int i = 0; i < 300; ++i) {
      const Eigen::Vector2d x(ux(rng), uy(rng));
      const Eigen::Vector2d g = (M * x.homogeneous()).hnormalized();
      img.emplace_back(x.x() + noise(rng), x.y() + noise(rng));
      ground.emplace_back(g.x(), g.y());
    }
    const cv::Mat H = cv::findHomography(img, ground, 0);
    Eigen::Matrix3d E;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) E(i, j) = H.at<double>(i, j);
    const auto p = pose_from_plane_homography(E, focal, focal, cx, cy);
    EXPECT_TRUE(p);
    if (!p) return 180.0;
    const Eigen::Vector3d a = geo::ypr_deg_from_attitude(p->q_world_camera * downward_camera_mount().conjugate());
    return std::hypot(a.y() - 6, a.z() + 4);
  };
  const double wide = tilt_error(600, 4);       // 94 degree field of view, 4 m up (the swarm's followers)
  const double narrow = tilt_error(6000, 2000);  // 12 degrees, 2 km up
  std::printf("tilt error: wide lens %.3f deg, narrow lens %.3f deg\n", wide, narrow);
  EXPECT_LT(wide, 0.1);
  EXPECT_LT(narrow, 0.5);
  EXPECT_LT(wide, narrow);
}

}  // namespace
}  // namespace skyfix
