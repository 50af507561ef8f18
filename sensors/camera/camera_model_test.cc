#include "skyfix/sensors/camera/camera_model.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <fstream>

#include "skyfix/core/base/diagnostics.h"

#include "skyfix/test/kit/data.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

// Every pixel on a grid over the image whose ray lies within `max_theta` of the axis (a
// fisheye's image corners can lie outside its image circle).
void expect_round_trip(const CameraModel& cam, double tolerance_px, double max_theta = M_PI) {
  double worst = 0;
  int tested = 0;
  for (int v = 0; v < cam.height(); v += cam.height() / 24)
    for (int u = 0; u < cam.width(); u += cam.width() / 32) {
      const Eigen::Vector2d px(u, v);
      const Eigen::Vector3d ray = cam.unproject(px);
      EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
      if (std::acos(ray.z()) > max_theta) continue;
      ++tested;
      const auto back = cam.project(ray * 7.5);
      ASSERT_TRUE(back.has_value()) << u << "," << v;
      worst = std::max(worst, (*back - px).norm());
    }
  EXPECT_GT(tested, 500);
  EXPECT_LT(worst, tolerance_px) << cam.model();
}

}  // namespace

TEST(CameraModel, PinholeWithStrongDistortionRoundTripsBelow1e6Px) {
  const auto cam = PinholeCamera::make(640, 480, 500, 505, 321.5, 238.2, {-0.28, 0.09, 0.0012, -0.0021, -0.015});
  expect_round_trip(*cam, 1e-6);
}

TEST(CameraModel, FisheyeRoundTripsBelow1e6PxBeyondNinetyDegrees) {
  const auto cam = FisheyeCamera::make(1280, 960, 300, 300, 640, 480, {0.05, -0.01, 0.002, -0.0005});
  expect_round_trip(*cam, 1e-6, 1.65);
  // A ray 95 degrees off axis still projects (a fisheye sees behind its own plane).
  const double t = 95 * M_PI / 180;
  EXPECT_TRUE(cam->project({std::sin(t), 0, std::cos(t)}).has_value());
}

TEST(CameraModel, PinholeAgreesWithOpenCvProjectPoints) {
  const PinholeCamera::Distortion d{-0.28, 0.09, 0.0012, -0.0021, -0.015};
  const auto cam = PinholeCamera::make(640, 480, 500, 505, 321.5, 238.2, d);
  std::vector<cv::Point3d> pts = {{0.1, -0.2, 1}, {0.5, 0.3, 2}, {-1, 0.7, 3}, {0, 0, 1}};
  std::vector<cv::Point2d> ref;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cam->K(), std::vector<double>(d.begin(), d.end()), ref);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto px = cam->project({pts[i].x, pts[i].y, pts[i].z});
    EXPECT_NEAR(px->x(), ref[i].x, 1e-9);
    EXPECT_NEAR(px->y(), ref[i].y, 1e-9);
  }
}

TEST(CameraModel, FisheyeAgreesWithOpenCvFisheye) {
  const FisheyeCamera::Distortion d{0.05, -0.01, 0.002, -0.0005};
  const auto cam = FisheyeCamera::make(1280, 960, 300, 310, 640, 470, d);
  std::vector<cv::Point3d> pts = {{0.1, -0.2, 1}, {0.9, 0.3, 1}, {-1, 0.7, 0.5}};
  std::vector<cv::Point2d> ref;
  cv::fisheye::projectPoints(pts, ref, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cam->K(),
                             std::vector<double>(d.begin(), d.end()));
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto px = cam->project({pts[i].x, pts[i].y, pts[i].z});
    EXPECT_NEAR(px->x(), ref[i].x, 1e-9);
    EXPECT_NEAR(px->y(), ref[i].y, 1e-9);
  }
}

TEST(CameraModel, ScaledCameraSeesTheSameRaysInTheResizedImage) {
  const auto cam = PinholeCamera::make(4000, 3000, 2775, 2775, 1999.5, 1499.5, {-0.1, 0.02, 0, 0, 0});
  const auto small = cam->scaled(0.3);
  EXPECT_EQ(small->width(), 1200);
  EXPECT_NEAR(small->fx(), 832.5, 1e-9);
  const Eigen::Vector3d p(0.3, -0.2, 1);
  const auto a = cam->project(p), b = small->project(p);
  EXPECT_NEAR(b->x(), 0.3 * (a->x() + 0.5) - 0.5, 1e-9);
  EXPECT_NEAR(b->y(), 0.3 * (a->y() + 0.5) - 0.5, 1e-9);
}

// A rig camera for frames downscaled from it: the same camera at the frames' own size; another
// aspect ratio is an error that names the camera.
TEST(CameraModel, CameraForFramesScalesTheRigOrRefusesAnotherAspect) {
  const std::shared_ptr<const CameraModel> fe =
      FisheyeCamera::make(800, 800, 260, 260, 399.5, 399.5, {0.05, -0.01, 0.002, -0.0005});
  EXPECT_EQ(camera_for_frames(fe, {800, 800}, "cam").get(), fe.get());
  const auto half = camera_for_frames(fe, {400, 400}, "cam");
  EXPECT_EQ(half->model(), "fisheye");
  EXPECT_EQ(half->width(), 400);
  EXPECT_NEAR(half->fx(), 130, 1e-9);
  EXPECT_NEAR(half->cx(), 199.5, 1e-9);
  const Eigen::Vector3d ray(0.9, -0.3, 0.4);  // 66 deg off the axis
  EXPECT_NEAR((half->unproject(*half->project(ray)) - ray.normalized()).norm(), 0, 1e-9);
  const std::shared_ptr<const CameraModel> ph = PinholeCamera::make(1600, 901, 889, 889, 799.5, 450, {});
  const auto ph_half = camera_for_frames(ph, {800, 450}, "cam");  // scaled() would round 450.5 to 451
  EXPECT_EQ(ph_half->height(), 450);
  EXPECT_NEAR(ph_half->fx(), 444.5, 1e-9);
  try {
    camera_for_frames(fe, {640, 480}, "odometry: camera.down");
    ADD_FAILURE() << "another aspect ratio must throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("odometry: camera.down: frames are 640x480, not a scaled 800x800"),
              std::string::npos)
        << e.what();
  }
}

TEST(CameraModel, LoadsRigTomlAndOpenCvCalibrations) {
  testing::TempDir dir("camera");
  dir.write("rig.toml", R"([camera.down]
model = "pinhole"
width = 640
height = 480
fx = 500.0
fy = 500.0
cx = 319.5
cy = 239.5
distortion = [-0.1, 0.01, 0.0, 0.0]

[camera.up]
model = "fisheye"
width = 1280
height = 960
fx = 300
fy = 300
cx = 640
cy = 480
distortion = [0.05, -0.01, 0.002, -0.0005]
)");
  const auto rig = load_rig_cameras(dir / "rig.toml");
  ASSERT_EQ(rig.size(), 2u);
  EXPECT_EQ(rig.at("down")->model(), "pinhole");
  EXPECT_EQ(rig.at("up")->model(), "fisheye");
  EXPECT_EQ(rig.at("down")->distortion()[0], -0.1);

  {
    cv::FileStorage fs((dir / "calib.yaml").string(), cv::FileStorage::WRITE);
    fs << "image_width" << 1920 << "image_height" << 1080;
    fs << "camera_matrix" << cv::Mat(cv::Matx33d(1400, 0, 960, 0, 1401, 540, 0, 0, 1));
    fs << "distortion_coefficients" << cv::Mat(cv::Matx<double, 1, 5>(-0.2, 0.05, 0, 0, 0));
  }
  const auto cal = load_opencv_calibration(dir / "calib.yaml");
  EXPECT_EQ(cal->model(), "pinhole");
  EXPECT_EQ(cal->width(), 1920);
  EXPECT_EQ(cal->fy(), 1401);

  dir.write("bad.toml", "[camera.x]\nmodel = \"pinhole\"\nwidth = 10\n");
  try {
    load_rig_cameras(dir / "bad.toml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.toml:1:1: camera.x needs numbers for: height, fx, fy, cx, cy"), std::string::npos)
        << e.what();
  }
}

TEST(CameraModel, LoadsTheDroneTrackingJsonCalibrations) {
  SKYFIX_REQUIRE_DATA(data, "drone-tracking");
  const auto cam = load_opencv_calibration(data / "calibration" / "gopro3" / "gopro3.json");
  EXPECT_EQ(cam->width(), 1920);
  EXPECT_EQ(cam->height(), 1080);
  EXPECT_GT(cam->fx(), 500);
  EXPECT_EQ(cam->model(), "pinhole");
}

TEST(CameraModel, IntrinsicsFromExifOfDownscaledImages) {
  // seneca: FocalLength 4.3 mm, FocalPlaneXResolution 16393.44 px/inch for a 4000 px frame,
  // shipped at 1200 px: the data set's README works out ~833 px.
  ExifOptics s;
  s.focal_mm = 4.3;
  s.focal_plane_x_res = 16393.44;
  s.focal_plane_unit = 2;
  s.native_width = 4000;
  EXPECT_NEAR(camera_from_exif(s, 1200, 900)->fx(), 833.0, 1.0);
  // brighton-beach: only the 35 mm equivalent (20 mm): 20/36 x 1600 = 889 px (README).
  ExifOptics b;
  b.focal_mm = 3.6;
  b.focal_35mm = 20;
  EXPECT_NEAR(camera_from_exif(b, 1600, 900)->fx(), 888.9, 0.1);
  EXPECT_THROW(camera_from_exif(ExifOptics{}, 100, 100), Error);
}

}  // namespace skyfix
