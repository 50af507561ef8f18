#include "skyfix/estimators/georef/image_chain.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <utility>

#include "skyfix/core/geo/frames.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/sim/renderer.h"
#include "skyfix/test/kit/worlds.h"

namespace skyfix {
namespace {

// A simulated camera that climbs from 60 to 75 m, turns through 40 degrees of heading and
// flies a curve of 170 m, 24 photos. Worst height and heading errors the chain finds, with the
// GPS exact and with 3 m of noise on each position.
std::pair<double, double> chain_errors(double gps_sigma_m) {
  static auto map = std::make_shared<const GeoRaster>(testing::small_world());
  auto cam = PinholeCamera::make(640, 480, 500, 500, 319.5, 239.5, {});
  const sim::Renderer r(map, cam);
  std::mt19937 rng(3);
  std::normal_distribution<double> gps(0, 1);
  std::vector<ChainPhoto> in;
  std::vector<double> height, heading;
  const int n = 24;
  for (int i = 0; i < n; ++i) {
    const double u = double(i) / (n - 1);
    height.push_back(60 + 15 * u);
    heading.push_back(std::fmod(350 + 40 * u, 360));
    const Eigen::Vector3d p(-80 + 160 * u, 30 * std::sin(3 * u), height.back());
    sim::CameraPose pose;
    pose.position = p;
    pose.q_world_camera = geo::attitude_from_ypr_deg(heading.back(), 0, 0) * sim::downward_camera_mount();
    const cv::Mat img = r.render(pose);
    ChainPhoto c;
    c.image = [img] { return img; };
    c.en = p.head<2>() + gps_sigma_m * Eigen::Vector2d(gps(rng), gps(rng));
    c.focal_px = 500;
    in.push_back(c);
  }
  const ImageChain c = chain_photos_to_track(in);
  EXPECT_EQ(c.runs, 1);
  double worst_h = 0, worst_yaw = 0;
  for (int i = 0; i < n; ++i) {
    EXPECT_TRUE(c.photos[i].ok) << i << ": " << c.photos[i].why;
    worst_h = std::max(worst_h, std::abs(c.photos[i].height_m - height[i]) / height[i]);
    worst_yaw = std::max(worst_yaw, std::abs(std::remainder(c.photos[i].heading_deg - heading[i], 360.0)));
  }
  std::printf("chain, GPS noise %.0f m: worst height error %.1f %%, worst heading error %.1f deg\n", gps_sigma_m,
              100 * worst_h, worst_yaw);
  return {worst_h, worst_yaw};
}

TEST(ImageChain, HeightAndHeadingOfASimulatedFlightFromItsImagesAndItsTrack) {
  const auto [h0, yaw0] = chain_errors(0);
  EXPECT_LT(h0, 0.02);
  EXPECT_LT(yaw0, 1.0);
  const auto [h3, yaw3] = chain_errors(3);
  EXPECT_LT(h3, 0.10);
  EXPECT_LT(yaw3, 10.0);
}

TEST(ImageChain, PhotosThatDoNotMatchBreakTheRunAndShortRunsAreNotFitted) {
  std::vector<ChainPhoto> in;
  cv::Mat noise(240, 320, CV_8U);
  for (int i = 0; i < 3; ++i) {
    cv::randu(noise, 0, 255);
    ChainPhoto c;
    c.image = [img = noise.clone()] { return img; };
    c.en = Eigen::Vector2d(10.0 * i, 0);
    c.focal_px = 300;
    in.push_back(c);
  }
  const ImageChain c = chain_photos_to_track(in);
  EXPECT_EQ(c.runs, 3);
  for (const auto& p : c.photos) {
    EXPECT_FALSE(p.ok);
    EXPECT_NE(p.why.find("run of matched photos is 1 long"), std::string::npos) << p.why;
  }
}

}  // namespace
}  // namespace skyfix
