// The odometry, fusion and flow plugins, one node at a time under the NodeRunner.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <fstream>

#include "skyfix/core/geo/geodesy.h"
#include "skyfix/core/msg/basic.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/core/msg/vision.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/test/kit/node_runner.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

constexpr Timestamp kSec = 1000000000;

msg::Image textured_frame(int dx, int dy) {
  cv::Mat noise(700, 900, CV_8U);
  cv::RNG r(3);
  r.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::Mat big;
  cv::GaussianBlur(noise, big, cv::Size(0, 0), 2.0);
  cv::normalize(big, big, 0, 255, cv::NORM_MINMAX);
  msg::Image img;
  img.pixels = big(cv::Rect(100 + dx, 100 + dy, 640, 480)).clone();
  return img;
}

TEST(OdometryPlugins, KltTrackerPairsTheFirstFrameWithNothingThenTracks) {
  testing::NodeRunner r("type = \"klt_tracker\"\nmax_tracks = 200");
  r.feed("image", 0, textured_frame(0, 0));
  r.feed("image", kSec / 10, textured_frame(5, -3));
  r.run();
  const auto& out = r.outputs("matches");
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(out[0].get<msg::Matches>().matches.empty());
  const auto& m = out[1].get<msg::Matches>();
  ASSERT_GT(m.matches.size(), 150u);
  EXPECT_EQ(m.query.extractor, "klt");
  int good = 0;
  for (const auto& mm : m.matches) {
    const cv::Point2f d = m.query.keypoints[mm.queryIdx].pt - m.train.keypoints[mm.trainIdx].pt;
    good += std::abs(d.x + 5) < 0.2 && std::abs(d.y - 3) < 0.2;
  }
  EXPECT_GT(good, static_cast<int>(m.matches.size() * 9 / 10));
}

// With a fisheye rig the tracker keeps its tracks within max_ray_angle_deg (45) of the axis:
// here the rig is 320x240 and the frames twice that, so the cone is a disc of 200 * pi/4 px.
TEST(OdometryPlugins, KltTrackerWithAFisheyeRigKeepsItsTracksInsideTheCone) {
  testing::TempDir tmp("klt_rig");
  std::ofstream(tmp / "rig.toml") << "[camera.down]\nmodel = \"fisheye\"\nwidth = 320\nheight = 240\nfx = 100\n"
                                     "fy = 100\ncx = 159.5\ncy = 119.5\ndistortion = []\n";
  testing::NodeRunner r("type = \"klt_tracker\"\nmax_tracks = 200\nrig = \"" + (tmp / "rig.toml").string() + "\"");
  r.feed("image", 0, textured_frame(0, 0));
  r.feed("image", kSec / 10, textured_frame(5, -3));
  r.run();
  const auto& m = r.outputs("matches").at(1).get<msg::Matches>();
  EXPECT_GT(m.matches.size(), 150u);  // the whole budget, inside the disc (a third of the frame)
  const double radius = 200 * M_PI / 4;
  for (const auto& k : m.query.keypoints) EXPECT_LE(std::hypot(k.pt.x - 319.5, k.pt.y - 239.5), radius + 1);
  for (const auto& k : m.train.keypoints) EXPECT_LE(std::hypot(k.pt.x - 319.5, k.pt.y - 239.5), radius + 1);
  testing::NodeRunner wrong("type = \"klt_tracker\"\ncamera = \"up\"\nrig = \"" + (tmp / "rig.toml").string() + "\"");
  wrong.feed("image", 0, textured_frame(0, 0));
  try {
    wrong.run();
    ADD_FAILURE() << "a rig without the camera named must not run";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("no [camera.up] (set `camera` to one of: down)"), std::string::npos)
        << e.what();
  }
}

// A level camera at 100 m, flying north at 10 m/s: synthetic tracks of ground points.
msg::Matches ground_tracks(const CameraModel& cam, double north_prev, double north_cur) {
  msg::Matches m;
  const Eigen::Quaterniond q_wc = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  // q_wc: camera x = east, y = south, z = down (image up = north).
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d g((i % 20) * 6.0 - 57, (i / 20) * 6.0 - 27 + north_prev, 0);
    const auto a = cam.project(q_wc.conjugate() * (g - Eigen::Vector3d(0, north_prev, 100)));
    const auto b = cam.project(q_wc.conjugate() * (g - Eigen::Vector3d(0, north_cur, 100)));
    if (!a || !b) continue;
    m.train.keypoints.emplace_back(cv::Point2f(float(a->x()), float(a->y())), 1.f);
    m.query.keypoints.emplace_back(cv::Point2f(float(b->x()), float(b->y())), 1.f);
    m.matches.emplace_back(int(m.matches.size()), int(m.matches.size()), 0.f);
  }
  m.query.image_size = m.train.image_size = cv::Size(cam.width(), cam.height());
  return m;
}

// Level, heading north: q_world_body for FRD with x north, y east, z down.
msg::Attitude level_north() {
  Eigen::Matrix3d r;
  r << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  return {Eigen::Quaterniond(r)};
}

TEST(OdometryPlugins, HomographyOdometrySumsFromTheGnssAnchor) {
  const auto cam = PinholeCamera::make(640, 480, 500, 500, 319.5, 239.5, {});
  testing::NodeRunner r("type = \"homography_odometry\"\nfx = 500\nheight_smoothing_s = 0");
  msg::GnssFix fix;
  fix.lat_deg = 47.0;
  fix.lon_deg = 9.0;
  fix.alt_m = 500;
  fix.h_std_m = 1;
  r.feed("gnss", 0, fix);
  for (int k = 0; k <= 10; ++k) {
    const Timestamp t = k * kSec / 10;
    msg::Matches m = ground_tracks(*cam, (k - 1) * 1.0, k * 1.0);
    if (k == 0) m.matches.clear();  // the tracker's first frame: nothing to pair
    r.feed("matches", t, m);
    r.feed("attitude", t, level_north());
    r.feed("height", t, msg::BaroSample{100, 0});
  }
  r.feed("attitude", 2 * kSec, level_north());
  r.feed("height", 2 * kSec, msg::BaroSample{100, 0});
  r.run();
  const auto& poses = r.outputs("pose");
  ASSERT_EQ(poses.size(), 11u);
  ASSERT_EQ(r.outputs("delta").size(), 10u);
  const auto& last = poses.back().get<msg::PoseEstimate>();
  const geo::UtmCoord a = geo::to_utm({47.0, 9.0});
  EXPECT_EQ(last.utm_zone, a.zone);
  EXPECT_NEAR(last.north_m - a.northing_m, 10.0, 0.01);  // 10 frames of 1 m north
  EXPECT_NEAR(last.east_m - a.easting_m, 0.0, 0.01);
  EXPECT_NEAR(last.heading_deg, 0.0, 1e-6);
  EXPECT_GT(last.covariance_enu(0, 0), 1.0);  // the anchor's 1 m plus the odometry
  const auto& d = r.outputs("delta")[0].get<msg::Displacement>();
  EXPECT_TRUE(d.valid);
  EXPECT_NEAR(d.dt_s, 0.1, 1e-9);
}

TEST(OdometryPlugins, HomographyOdometryRefusesAMissingCamera) {
  testing::NodeRunner r("type = \"homography_odometry\"");
  r.connect_empty("matches").connect_empty("attitude").connect_empty("height");
  EXPECT_ANY_THROW(r.run());
}

TEST(OdometryPlugins, FusionFlagsAGnssJumpThatVisualGpsContradicts) {
  testing::NodeRunner r("type = \"fusion\"");
  const geo::UtmCoord o = geo::to_utm({47.0, 9.0});
  auto latlon = [&](double de, double dn) { return geo::from_utm({o.easting_m + de, o.northing_m + dn, o.zone, o.north}); };
  for (int k = 0; k <= 200; ++k) {  // 20 s north at 10 m/s
    const Timestamp t = k * kSec / 10;
    const double n = k * 1.0;
    if (k > 0) {
      msg::Displacement d;
      d.valid = true;
      d.dt_s = 0.1;
      d.delta_enu = {0, 1, 0};
      d.covariance = Eigen::Matrix3d::Identity() * 1e-4;
      d.heading_deg = 0;
      r.feed("odometry", t, d);
    }
    if (k % 2 == 0) {
      const geo::LatLon ll = latlon(k > 100 ? 200 : 0, n);  // spoofed by 200 m east after 10 s
      msg::GnssFix g;
      g.lat_deg = ll.lat_deg;
      g.lon_deg = ll.lon_deg;
      g.alt_m = 500;
      g.h_std_m = 1.5;
      g.v_std_m = 3;
      r.feed("gnss", t, g);
    }
    if (k % 10 == 5) {
      msg::PoseEstimate v;
      v.status = msg::FixStatus::kOk;
      const geo::LatLon ll = latlon(0, n);
      v.lat_deg = ll.lat_deg;
      v.lon_deg = ll.lon_deg;
      v.covariance_enu = Eigen::Matrix3d::Identity() * 0.25;
      r.feed("vgps", t, v);
    }
  }
  r.run();
  const auto& poses = r.outputs("pose");
  ASSERT_GE(poses.size(), 200u);  // one per odometry frame (and one at the first fix)
  const auto& last = poses.back().get<msg::PoseEstimate>();
  EXPECT_NEAR(last.east_m - o.easting_m, 0, 1.0);
  EXPECT_NEAR(last.north_m - o.northing_m, 200, 1.0);
  EXPECT_NE(last.reason.find("GNSS flagged"), std::string::npos);
}

TEST(FlowPlugins, DecimateKeepsOneInNFromTheOffset) {
  testing::NodeRunner r("type = \"decimate\"\nevery = 3\noffset = 1");
  for (int k = 0; k < 10; ++k) r.feed("in", k, msg::Scalar{double(k)});
  r.run();
  std::vector<double> v;
  for (const auto& p : r.outputs("out")) v.push_back(p.get<msg::Scalar>().value);
  EXPECT_EQ(v, (std::vector<double>{1, 4, 7}));
}

TEST(FlowPlugins, DropWindowsCutsAnOutage) {
  testing::NodeRunner r("type = \"drop_windows\"\nwindows = [2, 5]");
  for (int k = 0; k < 8; ++k) r.feed("in", 10 * kSec + k * kSec, msg::Scalar{double(k)});
  r.run();
  std::vector<double> v;
  for (const auto& p : r.outputs("out")) v.push_back(p.get<msg::Scalar>().value);
  EXPECT_EQ(v, (std::vector<double>{0, 1, 5, 6, 7}));  // seconds 2, 3, 4 after the first are gone
}

TEST(MatchingPlugins, SequentialMatcherMatchesEachFrameToThePreviousOne) {
  testing::NodeRunner ex("type = \"sift\"\nn_features = 300");
  ex.feed("image", 0, textured_frame(0, 0));
  ex.feed("image", 1, textured_frame(20, 10));
  ex.run();
  testing::NodeRunner m("type = \"sequential_matcher\"");
  for (const auto& f : ex.outputs("features")) m.feed("features", f);
  m.run();
  const auto& out = m.outputs("matches");
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(out[0].get<msg::Matches>().matches.empty());
  const auto& mm = out[1].get<msg::Matches>();
  ASSERT_GT(mm.matches.size(), 50u);
  int good = 0;
  for (const auto& x : mm.matches) {
    const cv::Point2f d = mm.query.keypoints[x.queryIdx].pt - mm.train.keypoints[x.trainIdx].pt;
    good += std::abs(d.x + 20) < 1 && std::abs(d.y + 10) < 1;
  }
  EXPECT_GT(good, static_cast<int>(mm.matches.size() * 9 / 10));
}

}  // namespace
}  // namespace skyfix
