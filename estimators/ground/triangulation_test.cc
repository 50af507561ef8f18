#include "skyfix/estimators/ground/triangulation.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

namespace skyfix {
namespace {

// The ground stereo tracker paper's geometry: two upward-looking fisheye cameras 0.72 m apart on the ground (camera
// x east, y north, z up: the world's own axes), a drone 1-2 m above them.
struct Rig {
  std::shared_ptr<const CameraModel> cam =
      make_camera("fisheye", 1280, 960, 360, 360, 639.5, 479.5, {0.02, -0.005, 0.001, 0});
  std::vector<Eigen::Vector3d> centres = {{-0.36, 0, 0}, {0.36, 0, 0}};
  std::vector<TriangulationView> views(const Eigen::Vector3d& x) const {
    std::vector<TriangulationView> v;
    for (const auto& c : centres) {
      TriangulationView t;
      t.camera = cam, t.centre = c;
      t.pixel = *cam->project(x - c);
      v.push_back(t);
    }
    return v;
  }
};

TEST(Triangulation, ExactPixelsGiveThePointForAnyCameraModel) {
  const Rig rig;
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(0.1, 0.3, 1.5), Eigen::Vector3d(-1.2, 1.0, 1.0),
                                   Eigen::Vector3d(1.4, -1.3, 2.0)}) {
    const TriangulatedPoint p = triangulate(rig.views(x));
    ASSERT_TRUE(p.ok) << p.why;
    EXPECT_LT((p.position - x).norm(), 1e-6);
    EXPECT_LT(p.reprojection_rms_px, 1e-6);
    EXPECT_GT(p.max_ray_angle_deg, 10);
  }
  // A pinhole pair looking up works the same way.
  Rig pin;
  pin.cam = make_camera("pinhole", 1280, 960, 700, 700, 639.5, 479.5, {});
  const TriangulatedPoint p = triangulate(pin.views({0.2, 0.1, 1.8}));
  ASSERT_TRUE(p.ok) << p.why;
  EXPECT_LT((p.position - Eigen::Vector3d(0.2, 0.1, 1.8)).norm(), 1e-6);
}

// 1 px of detection noise: the spread of 400 triangulations against the covariance Ceres
// gives, axis by axis, and the RMSE in millimetres (the seed's SVR reached 10.8 mm).
TEST(Triangulation, TheCovarianceMatchesTheSpreadOfNoisyDetections) {
  const Rig rig;
  const Eigen::Vector3d x(0.3, -0.4, 1.5);
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0, 1);
  Eigen::Matrix3d predicted = Eigen::Matrix3d::Zero(), spread = Eigen::Matrix3d::Zero();
  const int trials = 400;
  for (int k = 0; k < trials; ++k) {
    auto v = rig.views(x);
    for (auto& t : v) t.pixel += Eigen::Vector2d(n(rng), n(rng));
    const TriangulatedPoint p = triangulate(v);
    ASSERT_TRUE(p.ok) << p.why;
    predicted += p.covariance / trials;
    spread += (p.position - x) * (p.position - x).transpose() / trials;
  }
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(predicted(a, a), spread(a, a), 0.2 * spread(a, a)) << "axis " << a;
  std::printf("1 px noise at 1.5 m: RMSE %.1f mm (east %.1f, north %.1f, up %.1f)\n", 1e3 * std::sqrt(spread.trace()),
              1e3 * std::sqrt(spread(0, 0)), 1e3 * std::sqrt(spread(1, 1)), 1e3 * std::sqrt(spread(2, 2)));
}

TEST(Triangulation, OneViewParallelRaysAndAPointBehindACameraAreRefusedWithTheReason) {
  const Rig rig;
  auto one = rig.views({0, 0, 1.5});
  one.pop_back();
  EXPECT_NE(triangulate(one).why.find("two are needed"), std::string::npos);
  // A point far away: the two rays are within a hundredth of a degree.
  EXPECT_NE(triangulate(rig.views({0, 0, 5000})).why.find("parallel"), std::string::npos);
  // Rays that meet below the ground, behind both upward cameras.
  auto behind = rig.views({0, 0, 1.5});
  std::swap(behind[0].pixel, behind[1].pixel);
  const TriangulatedPoint p = triangulate(behind);
  EXPECT_FALSE(p.ok);
  EXPECT_NE(p.why.find("behind camera"), std::string::npos) << p.why;
}

}  // namespace
}  // namespace skyfix
