// The georef plugin's nodes in isolation (NodeRunner): helmert_fit and blur_gate.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "skyfix/core/geo/geodesy.h"
#include "skyfix/core/msg/basic.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/test/kit/node_runner.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

constexpr Timestamp kSec = 1000000000;
constexpr Timestamp kStart = 1780000000 * kSec;

TEST(GeorefPlugins, HelmertFitAlignsAShiftedAndRotatedTrackOntoGnss) {
  testing::TempDir dir("helmert_fit");
  testing::NodeRunner r("type = \"helmert_fit\"\npath = \"" + (dir / "h.json").string() + "\"");
  // Reference fixes along a square; estimates rotated by 2 degrees about the first corner and
  // shifted 5 m east: the fit must find 2 degrees and the shift.
  const geo::UtmCoord o = geo::to_utm({47.0, 8.0});
  const double a = -2 * M_PI / 180;
  for (int k = 0; k < 40; ++k) {
    const double e = 100 * std::cos(k * 0.16), n = 100 * std::sin(k * 0.23);
    const geo::LatLon truth = geo::from_utm({o.easting_m + e, o.northing_m + n, o.zone, true});
    msg::GnssFix g;
    g.lat_deg = truth.lat_deg, g.lon_deg = truth.lon_deg, g.alt_m = 500;
    r.feed("to", kStart + k * kSec, g);
    const double ee = std::cos(a) * e - std::sin(a) * n + 5, nn = std::sin(a) * e + std::cos(a) * n;
    const geo::LatLon est = geo::from_utm({o.easting_m + ee, o.northing_m + nn, o.zone, true});
    msg::PoseEstimate p;
    p.status = msg::FixStatus::kOk;
    p.lat_deg = est.lat_deg, p.lon_deg = est.lon_deg, p.alt_m = 500;
    r.feed("from", kStart + k * kSec, p);
  }
  r.run();
  const std::string json = testing::read_file(dir / "h.json");
  ASSERT_FALSE(json.empty());
  EXPECT_TRUE(std::filesystem::exists(dir / "h.txt"));
  const auto at = json.find("\"rotation_omega_phi_kappa_rad\": [");
  ASSERT_NE(at, std::string::npos) << json;
  double omega, phi, kappa;
  ASSERT_EQ(std::sscanf(json.c_str() + at + 33, "%lf, %lf, %lf", &omega, &phi, &kappa), 3) << json.substr(at, 80);
  EXPECT_NEAR(kappa, 2 * M_PI / 180, 1e-6);  // the inverse rotation: from estimate to truth
  EXPECT_NEAR(omega, 0, 1e-6);
  const auto rms = json.find("\"residual_rms_m\": ");
  EXPECT_LT(std::stod(json.substr(rms + 18)), 1e-3);
}

TEST(GeorefPlugins, BlurGateDropsBlurredFramesAndReportsEveryScore) {
  testing::NodeRunner r("type = \"blur_gate\"\nmax_blur = 0.35");
  cv::Mat sharp(200, 200, CV_8U);
  cv::randu(sharp, 0, 255);
  cv::GaussianBlur(sharp, sharp, {0, 0}, 1.0);
  cv::Mat blurred;
  cv::GaussianBlur(sharp, blurred, {0, 0}, 6.0);
  const auto image = [](const cv::Mat& m) {
    msg::Image i;
    i.pixels = m;
    return i;
  };
  r.feed("image", kStart, image(sharp));
  r.feed("image", kStart + kSec, image(blurred));
  r.feed("image", kStart + 2 * kSec, image(sharp));
  r.run();
  ASSERT_EQ(r.outputs("blur").size(), 3u);
  EXPECT_LT(r.outputs("blur")[0].get<msg::Scalar>().value, 0.35);
  EXPECT_GT(r.outputs("blur")[1].get<msg::Scalar>().value, 0.35);
  ASSERT_EQ(r.outputs("image").size(), 2u);
  EXPECT_EQ(r.outputs("image")[1].timestamp(), kStart + 2 * kSec);
}

}  // namespace
}  // namespace skyfix
