#include "skyfix/sensors/map/geo_raster.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/test/kit/data.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

// gdalinfo -json, an independent reader of the same file, parsed with cv::FileStorage.
cv::FileStorage gdalinfo_json(const std::filesystem::path& tif, const testing::TempDir& dir) {
  const auto out = dir / (tif.stem().string() + ".json");
  const std::string cmd = "gdalinfo -json -nomd '" + tif.string() + "' > '" + out.string() + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return cv::FileStorage(out.string(), cv::FileStorage::READ);
}

Eigen::Vector2d point(const cv::FileNode& n) { return {double(n[0]), double(n[1])}; }

}  // namespace

TEST(GeoRaster, NaipPixelToWorldMatchesGdalinfoCornersWithinACentimetre) {
  SKYFIX_REQUIRE_DATA(data, "naip-nd");
  testing::TempDir dir("naip");
  int checked = 0;
  for (const auto& e : std::filesystem::directory_iterator(data)) {
    if (e.path().extension() != ".tif") continue;
    SCOPED_TRACE(e.path().filename().string());
    const GeoRaster r = GeoRaster::load(e.path());
    cv::FileStorage info = gdalinfo_json(e.path(), dir);
    ASSERT_TRUE(info.isOpened());
    EXPECT_EQ(r.width(), int(info["size"][0]));
    EXPECT_EQ(r.height(), int(info["size"][1]));
    EXPECT_EQ(r.image().channels(), 3) << "RGB of the RGBN bands";
    const cv::FileNode cc = info["cornerCoordinates"];
    const Eigen::Vector2d ul(-0.5, -0.5), lr(r.width() - 0.5, r.height() - 0.5), ur(r.width() - 0.5, -0.5);
    EXPECT_LT((r.pixel_to_crs(ul) - point(cc["upperLeft"])).norm(), 0.01);
    EXPECT_LT((r.pixel_to_crs(lr) - point(cc["lowerRight"])).norm(), 0.01);
    EXPECT_LT((r.pixel_to_crs(ur) - point(cc["upperRight"])).norm(), 0.01);
    // WGS84 corners: gdalinfo prints 7 decimals (about 1 cm), so compare to that precision.
    const cv::FileNode ring = info["wgs84Extent"]["coordinates"][0];
    const geo::LatLon ll = r.pixel_to_latlon(ul);
    EXPECT_NEAR(ll.lon_deg, double(ring[0][0]), 1.5e-7);
    EXPECT_NEAR(ll.lat_deg, double(ring[0][1]), 1.5e-7);
    // and UTM 14N agrees with the native NAD83 / UTM 14N coordinates (NAD83 ~ WGS84 here).
    const auto u = r.pixel_to_utm(ul);
    EXPECT_EQ(u.zone, 14);
    EXPECT_LT(std::hypot(u.easting_m - double(cc["upperLeft"][0]), u.northing_m - double(cc["upperLeft"][1])), 2.0);
    EXPECT_NEAR(r.gsd_m(), 5.0, 0.01);
    // pixel <-> world is exact both ways
    const Eigen::Vector2d px(123.25, 456.75);
    EXPECT_LT((r.utm_to_pixel(r.pixel_to_utm(px)) - px).norm(), 1e-6);
    ++checked;
  }
  EXPECT_EQ(checked, 6);
}

TEST(GeoRaster, AeroVlocCornerFormEqualsAnEquivalentGeoTiff) {
  SKYFIX_REQUIRE_DATA(data, "aero-vloc");
  testing::TempDir dir("aero");
  const GeoRaster a = GeoRaster::load_with_corners_file(data / "map" / "map_metadata.txt", "0.png");
  a.save_geotiff(dir / "equivalent.tif");
  const GeoRaster b = GeoRaster::load(dir / "equivalent.tif");
  ASSERT_EQ(a.width(), b.width());
  EXPECT_EQ(cv::norm(a.image(), b.image(), cv::NORM_INF), 0.0);
  for (double y : {-0.5, 0.0, 300.25, 1229.5})
    for (double x : {-0.5, 0.0, 640.5, 1279.5}) {
      const geo::LatLon p = a.pixel_to_latlon({x, y}), q = b.pixel_to_latlon({x, y});
      EXPECT_NEAR(p.lat_deg, q.lat_deg, 1e-10);
      EXPECT_NEAR(p.lon_deg, q.lon_deg, 1e-10);
    }
  // The corners are the outer corners of the corner pixels.
  EXPECT_NEAR(a.pixel_to_latlon({-0.5, -0.5}).lat_deg, 55.5441183336449, 1e-12);
  EXPECT_NEAR(a.pixel_to_latlon({1279.5, 1229.5}).lon_deg, 38.25085304785159, 1e-12);
  // The README's ground truth for query 0 lies at pixel ~(421, 583) of 0.png.
  const Eigen::Vector2d q = a.latlon_to_pixel({55.542349, 38.246245});
  EXPECT_NEAR(q.x(), 421, 1.0);
  EXPECT_NEAR(q.y(), 583, 1.0);
  EXPECT_NEAR(a.gsd_m(), 0.338, 0.003) << "README: 0.338 m/px";
}

TEST(GeoRaster, WarpToUtmKeepsGeolocation) {
  SKYFIX_REQUIRE_DATA(data, "aero-vloc");
  const GeoRaster a = GeoRaster::load_with_corners_file(data / "map" / "map_metadata.txt", "0.png");
  const GeoRaster u = a.warp_to_utm(0.5);
  EXPECT_NEAR(u.gsd_m(), 0.5, 1e-6);
  EXPECT_FALSE(u.is_geographic());
  // A pixel of the warped raster shows the same ground as the original at that place.
  for (const Eigen::Vector2d& px : {Eigen::Vector2d(300, 200), Eigen::Vector2d(700, 600)}) {
    const Eigen::Vector2d src = a.latlon_to_pixel(u.pixel_to_latlon(px));
    const cv::Vec3b w = u.image().at<cv::Vec3b>(int(px.y()), int(px.x()));
    const cv::Vec3b o = a.image().at<cv::Vec3b>(int(std::lround(src.y())), int(std::lround(src.x())));
    EXPECT_LT(cv::norm(cv::Vec3d(w) - cv::Vec3d(o)), 60.0);
  }
}

TEST(GeoRaster, SavedGeoTiffReloadsIdentically) {
  testing::TempDir dir("save");
  cv::Mat img(60, 80, CV_8UC3);
  cv::randu(img, 0, 255);
  const GeoRaster r(img, {}, {500000, 0.5, 0, 5200000, 0, -0.5}, crs_wkt_from_epsg(32614));
  r.save_geotiff(dir / "w.tif");
  const GeoRaster s = GeoRaster::load(dir / "w.tif");
  EXPECT_EQ(cv::norm(img, s.image(), cv::NORM_INF), 0.0);
  EXPECT_EQ(s.geotransform(), r.geotransform());
  EXPECT_EQ(s.pixel_to_utm({10, 10}).zone, 14);
  EXPECT_NEAR(s.pixel_to_utm({10, 10}).easting_m, 500005.25, 1e-3);
  EXPECT_THROW(GeoRaster::load(dir / "missing.tif"), Error);
}

TEST(GeoRaster, TileGridCoversTheRasterWithExactTransforms) {
  const auto tiles = make_tile_grid(934, 724, 512, 0.5);
  ASSERT_EQ(tiles.size(), 6u);
  cv::Mat covered(724, 934, CV_8U, cv::Scalar(0));
  for (const auto& t : tiles) {
    EXPECT_EQ(t.rect.width, 512);
    EXPECT_TRUE((t.rect & cv::Rect(0, 0, 934, 724)) == t.rect) << "no tile hangs over the edge";
    covered(t.rect).setTo(255);
    const Eigen::Vector2d p(17.5, 300.25);
    EXPECT_EQ(t.to_tile(t.to_raster(p)), p);
  }
  EXPECT_EQ(cv::countNonZero(covered), 934 * 724);
  EXPECT_EQ(tiles[1].rect.x, 256);
  EXPECT_EQ(tiles[2].rect.x, 934 - 512);
  EXPECT_EQ(make_tile_grid(300, 200, 512, 0.5).size(), 1u);
  EXPECT_THROW(make_tile_grid(100, 100, 64, 1.0), Error);
}

}  // namespace skyfix
