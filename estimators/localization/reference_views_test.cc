// Reference views: a photo's georeference (the ground homography and the swarm paper's eq. 2),
// the reasons a photo is not a view, and the tile database of views.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/core/geo/geodesy.h"
#include "skyfix/estimators/localization/map_store.h"
#include "skyfix/estimators/localization/reference_views.h"
#include "skyfix/estimators/localization/tile_matcher.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/test/kit/images.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

cv::Mat texture(int w, int h, int seed) {
  cv::Mat img;
  cv::cvtColor(testing::multiscale_texture(w, h, seed, 16), img, cv::COLOR_GRAY2BGR);
  return img;
}

// One photo 100 m above flat ground at the frame origin, heading 30 deg, rolled by `roll_deg`.
PlacedPhotos one_photo(const std::filesystem::path& file, double roll_deg) {
  cv::imwrite(file.string(), texture(800, 600, 3));
  PlacedPhotos f{{}, geo::LocalEnu({47.0, 9.0, 400.0}), flat_ground(0.0)};
  PlacedPhoto p;
  p.file = file;
  p.r.name = file.filename().string();
  p.size = {800, 600};
  p.camera = make_camera("pinhole", 800, 600, 600, 600, 399.5, 299.5, {});
  p.antenna = {0, 0, 100};
  p.q_world_body = geo::attitude_from_ypr_deg(30, 0, roll_deg);
  p.place(Eigen::Vector3d::Zero(), f.frame);
  p.pose.q_world_camera = camera_attitude_from_body(p.q_world_body, downward_camera_mount());
  p.footprint = ground_footprint(*p.camera, p.pose, f.ground);
  p.r.positioned = true;
  p.r.height_m = 100;
  p.r.heading_from = "xmp flight yaw";
  f.photos.push_back(p);
  f.positioned = 1;
  return f;
}

Eigen::Vector2d utm_of_world(const PlacedPhotos& f, const Eigen::Vector3d& x, int zone) {
  const geo::LatLonAlt g = f.frame.reverse(x);
  const geo::UtmCoord u = geo::to_utm({g.lat_deg, g.lon_deg}, zone);
  return {u.easting_m, u.northing_m};
}

msg::Features no_features(const cv::Mat&, const cv::Mat&) { return {}; }

TEST(ReferenceViews, GroundGeoreferenceIsWhereEachViewPixelsRayMeetsTheGround) {
  testing::TempDir dir("views_ground");
  const PlacedPhotos f = one_photo(dir / "a.png", 10);
  const int zone = geo::utm_zone({47.0, 9.0});
  ReferenceViewOptions v;
  v.view_px = 400;  // half the photo: view pixel u is photo pixel 2u + 0.5
  double err = 1;
  ReferenceView view;
  const MapTile t = make_reference_view(f.photos[0], f, zone, v, no_features, true, &err, &view);
  EXPECT_EQ(t.rect.size(), cv::Size(400, 300));
  EXPECT_EQ(t.image.size(), cv::Size(400, 300));
  EXPECT_LT(err, 1e-3) << "a homography is exact for flat ground and a pinhole";
  for (const Eigen::Vector2d& q : {Eigen::Vector2d(17, 250), Eigen::Vector2d(199.5, 149.5), Eigen::Vector2d(390, 3)}) {
    const auto g = ground_point(*f.photos[0].camera, f.photos[0].pose, f.ground, 2 * q + Eigen::Vector2d(0.5, 0.5));
    ASSERT_TRUE(g);
    EXPECT_LT((t.utm_of(q) - utm_of_world(f, *g, zone)).norm(), 1e-3) << q.transpose();
  }
  EXPECT_NEAR(view.heading_deg, 30, 1e-6);
  EXPECT_EQ(view.georeference, "ground");
  // The Jacobian is the homography's derivative: a finite difference agrees.
  const Eigen::Vector2d q(120, 80);
  const Eigen::Matrix2d J = t.utm_jacobian(q);
  const double h = 1e-3;
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector2d d = Eigen::Vector2d::Unit(k) * h;
    EXPECT_LT(((t.utm_of(q + d) - t.utm_of(q - d)) / (2 * h) - J.col(k)).norm(), 1e-6);
  }
}

TEST(ReferenceViews, Eq2PutsTheViewCentreUnderTheCameraAndMissesTheTiltedPrincipalRay) {
  testing::TempDir dir("views_eq2");
  const int zone = geo::utm_zone({47.0, 9.0});
  ReferenceViewOptions v;
  v.view_px = 800;
  v.georeference = "eq2";
  for (const double roll : {0.0, 10.0}) {
    const PlacedPhotos f = one_photo(dir / "a.png", roll);
    double err = 0;
    const MapTile t = make_reference_view(f.photos[0], f, zone, v, no_features, false, &err);
    const Eigen::Vector2d c(399.5, 299.5);
    EXPECT_LT((t.utm_of(c) - utm_of_world(f, f.photos[0].pose.p_world, zone)).norm(), 1e-6);
    EXPECT_NEAR(t.gsd_m, 100.0 / 600.0, 1e-9);  // H / f
    // Image up runs along the heading (30 deg, a grid bearing on zone 32's central meridian).
    const Eigen::Vector2d up = t.utm_of(c - Eigen::Vector2d(0, 100)) - t.utm_of(c);
    EXPECT_NEAR(std::atan2(up.x(), up.y()) * 180 / M_PI, 30, 1e-6);
    const auto g = ground_point(*f.photos[0].camera, f.photos[0].pose, f.ground, c);
    const double miss = (t.utm_of(c) - utm_of_world(f, *g, zone)).norm();
    EXPECT_NEAR(miss, 100 * std::tan(roll * M_PI / 180), 0.01) << "roll " << roll;
    // Level: off only by UTM's scale factor (0.9996 on the central meridian: 4 cm at the
    // corners 100 m out), which eq. 2's ground metres leave out.
    if (roll == 0)
      EXPECT_LT(err, 0.05);
    else
      EXPECT_GT(err, miss);
  }
}

TEST(ReferenceViews, APhotoThatCannotBeAViewSaysWhy) {
  testing::TempDir dir("views_reasons");
  PlacedPhotos f = one_photo(dir / "a.png", 0);
  PlacedPhoto unplaced;
  unplaced.r.name = "b.jpg";
  unplaced.r.dropped = "no position: no EXIF GPS, and [track] path is not set";
  PlacedPhoto no_heading = f.photos[0];
  no_heading.r.name = "c.jpg";
  no_heading.r.heading_from.clear();
  PlacedPhoto blurred = f.photos[0];
  blurred.r.name = "d.jpg";
  blurred.r.dropped = "blurred: 0.41 > 0.35";
  f.photos.push_back(unplaced);
  f.photos.push_back(no_heading);
  f.photos.push_back(blurred);
  const ReferenceViewPlan plan = plan_reference_views(f);
  ASSERT_EQ(plan.photos, std::vector<std::size_t>{0});
  ASSERT_EQ(plan.dropped.size(), 3u);
  EXPECT_NE(plan.dropped[0].find("b.jpg: no position"), std::string::npos);
  EXPECT_NE(plan.dropped[1].find("c.jpg: no attitude"), std::string::npos);
  EXPECT_NE(plan.dropped[2].find("d.jpg: blurred"), std::string::npos);
  f.photos.erase(f.photos.begin());
  try {
    build_reference_views(f, MapBuildOptions{}, ReferenceViewOptions{});
    FAIL() << "no view, no database";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no photo can be a reference view: b.jpg: no position"), std::string::npos);
  }
}

TEST(ReferenceViews, TheDatabaseKeepsTheProjectiveGeoreferenceResumesAndLocalizesACropOfAView) {
  testing::TempDir dir("views_store");
  const PlacedPhotos f = one_photo(dir / "a.png", 8);
  MapBuildOptions o;
  o.features.n_features = 1500;
  ReferenceViewOptions v;
  v.view_px = 800;
  const auto file = dir / "ref.db";
  const MapStoreBuildReport a = build_reference_view_store(f, o, v, file);
  EXPECT_EQ(a.tiles, 1);
  EXPECT_EQ(a.reused, 0);
  EXPECT_EQ(build_reference_view_store(f, o, v, file).reused, 1) << "the same command resumes";
  const MapDatabase db = load_map_store(file);
  EXPECT_EQ(db.kind, "views");
  ASSERT_EQ(db.views.size(), 1u);
  EXPECT_EQ(db.views[0].name, "a.png");
  EXPECT_NEAR(db.views[0].height_m, 100, 1e-9);
  ASSERT_TRUE(db.tiles[0].px_to_utm_projective);
  const MapDatabase mem = build_reference_views(f, o, v);
  for (const Eigen::Vector2d& q : {Eigen::Vector2d(0, 0), Eigen::Vector2d(700, 500)})
    EXPECT_LT((db.tiles[0].utm_of(q) - mem.tiles[0].utm_of(q)).norm(), 1e-6);
  // Other settings: refused without --force, with the difference named.
  v.georeference = "eq2";
  try {
    build_reference_view_store(f, o, v, file);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("georeference (file: ground, now: eq2)"), std::string::npos) << e.what();
  }
  // A crop of the photo is localized where the ground homography puts it.
  const cv::Mat photo = cv::imread((dir / "a.png").string(), cv::IMREAD_COLOR);
  const cv::Rect crop(250, 150, 320, 240);
  const msg::Features q = FeatureExtractor(FeatureOptions{}).extract(photo(crop), cv::Mat());
  TileMatcherOptions mo;
  mo.mode = "global";
  mo.map_sigma_m = 0;
  TileMatcher m(std::make_shared<const MapDatabase>(db), mo);
  const LocalizeResult r = m.localize(q, 0);
  ASSERT_EQ(r.pose.status, msg::FixStatus::kOk) << r.pose.reason;
  const Eigen::Vector2d centre(crop.x + (crop.width - 1) / 2.0, crop.y + (crop.height - 1) / 2.0);
  const Eigen::Vector2d truth = db.tiles[0].utm_of(centre);
  EXPECT_LT(std::hypot(r.pose.east_m - truth.x(), r.pose.north_m - truth.y()), 0.2);
}

}  // namespace
}  // namespace skyfix
