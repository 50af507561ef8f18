// A camera's pose from image points and their 3D ground points over relief.
#include "skyfix/estimators/geometry/terrain_pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace skyfix {
namespace {

// A downward camera 900 m above hills (heights +-150 m) with a 1500 px lens sees 300 points;
// 30% of them are mismatched. The pose starts from one 40 m off and 3 degrees tilted (what a
// plane homography gives over relief).
TEST(TerrainPose, RecoversTheCameraOverReliefThroughOutliers) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> n(0, 0.5);
  const double f = 1500, cx = 319.5, cy = 239.5;
  const Eigen::Quaterniond q = (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(M_PI - 0.02, Eigen::Vector3d::UnitX()))
                                   .normalized();  // looking down, yawed, slightly tilted
  const Eigen::Vector3d centre(12, -7, 900);
  std::vector<Eigen::Vector2d> img;
  std::vector<Eigen::Vector3d> ground;
  while (img.size() < 300) {
    const Eigen::Vector2d px(320 + 310 * u(rng), 240 + 230 * u(rng));
    const Eigen::Vector3d ray = q * Eigen::Vector3d((px.x() - cx) / f, (px.y() - cy) / f, 1);
    // March to the hills z = 150 sin(x/200) cos(y/300).
    double s = 0;
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d p = centre + s * ray;
      s += (p.z() - 150 * std::sin(p.x() / 200) * std::cos(p.y() / 300)) / -ray.z() * 0.5;
    }
    Eigen::Vector3d g = centre + s * ray;
    g.z() = 150 * std::sin(g.x() / 200) * std::cos(g.y() / 300);
    img.push_back(px + Eigen::Vector2d(n(rng), n(rng)));
    ground.push_back(g);
  }
  for (std::size_t i = 0; i < img.size(); i += 3) ground[i] += Eigen::Vector3d(80 * u(rng), 80 * u(rng), 0);  // mismatches
  const Eigen::Quaterniond q0 = (q * Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX())).normalized();
  const auto p = pose_from_ground_points(img, ground, f, f, cx, cy, q0, centre + Eigen::Vector3d(40, 0, 60), {});
  ASSERT_TRUE(p.has_value());
  EXPECT_LT((p->centre - centre).norm(), 1.0) << p->centre.transpose();
  EXPECT_LT(p->q_world_camera.angularDistance(q), 1e-3);
  EXPECT_GE(p->n_inliers, 180);
  EXPECT_LE(p->n_inliers, 215);  // the mismatches out
  EXPECT_LT(p->rms_px, 1.0);
  // The stated covariance is about right: the error within 4 sigma on each axis.
  for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(p->centre[k] - centre[k]), 4 * std::sqrt(p->centre_covariance(k, k)) + 0.05);
}

TEST(TerrainPose, TooFewPointsIsNoPose) {
  const std::vector<Eigen::Vector2d> img(3, Eigen::Vector2d(1, 1));
  const std::vector<Eigen::Vector3d> ground(3, Eigen::Vector3d(0, 0, 0));
  EXPECT_FALSE(pose_from_ground_points(img, ground, 500, 500, 0, 0, Eigen::Quaterniond::Identity(),
                                       Eigen::Vector3d(0, 0, 100), {})
                   .has_value());
}

}  // namespace
}  // namespace skyfix
