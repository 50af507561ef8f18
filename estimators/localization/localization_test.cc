// Map database, tile store and tile matcher: georeference, storage, resume, R*Tree, the fit
// covariance, altitude and heading from a rendered frame, tracking and recovery.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <random>

#include <sqlite3.h>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/estimators/features/extractor.h"
#include "skyfix/estimators/localization/map_store.h"
#include "skyfix/estimators/localization/tile_matcher.h"
#include "skyfix/sensors/camera/camera_model.h"
#include "skyfix/sensors/sim/query_frames.h"
#include "skyfix/sensors/sim/renderer.h"
#include "skyfix/sensors/sim/world.h"
#include "skyfix/test/kit/data.h"
#include "skyfix/test/kit/temp_dir.h"
#include "skyfix/test/kit/worlds.h"

namespace skyfix {
namespace {

using testing::small_world;  // 512 m x 512 m at 0.5 m

MapBuildOptions small_build(int tile = 256, int features = 400) {
  MapBuildOptions b;
  b.tile_px = tile;
  b.overlap = 0.5;
  b.features.n_features = features;
  return b;
}

TEST(MapDatabase, TileGeoreferenceIsExactForUtmRasters) {
  const MapDatabase db = build_map({{"world", small_world()}}, small_build());
  ASSERT_EQ(db.tiles.size(), 49u);  // (1024 - 256) / 128 + 1 = 7 per side
  EXPECT_LT(db.max_affine_error_m, 1e-3);
  for (const auto& t : db.tiles) {
    for (const Eigen::Vector2d& p : {Eigen::Vector2d(0, 0), Eigen::Vector2d(100.5, 37.25), Eigen::Vector2d(255, 255)}) {
      const geo::UtmCoord u = small_world().pixel_to_utm(p + Eigen::Vector2d(t.rect.x, t.rect.y), db.utm_zone);
      EXPECT_NEAR((t.utm_of(p) - Eigen::Vector2d(u.easting_m, u.northing_m)).norm(), 0.0, 1e-3);
    }
    EXPECT_NEAR(t.gsd_m, 0.5, 1e-6);
    EXPECT_GT(t.features.keypoints.size(), 50u);
  }
  // tiles_near: nearest centre first, and only tiles that reach the circle.
  const Eigen::Vector2d c = db.tiles[24].center_utm();
  const auto near = db.tiles_near(c, 0);
  ASSERT_FALSE(near.empty());
  EXPECT_EQ(near[0], 24);
  for (int id : near) EXPECT_LE(db.tiles[id].bounds.exteriorDistance(c), 1e-9);
}

TEST(MapDatabase, CornerFormRastersAreGeoreferencedWithinCentimetres) {
  SKYFIX_REQUIRE_DATA(dir, "aero-vloc");
  const auto rasters = load_map_rasters(dir / "map" / "map_metadata.txt");
  ASSERT_EQ(rasters.size(), 2u);  // the header line is skipped
  const MapDatabase db = build_map(rasters, small_build(512, 100));
  EXPECT_LT(db.max_affine_error_m, 0.05);
  // The data set's ground truth point falls in 0.png near pixel (421, 583).
  const Eigen::Vector2d px = rasters[0].raster.latlon_to_pixel({55.542349, 38.246245});
  EXPECT_NEAR(px.x(), 421, 1.5);
  EXPECT_NEAR(px.y(), 583, 1.5);
}

TEST(MapStore, RoundTripsEveryTileAndAnswersSpatialQueries) {
  testing::TempDir tmp("mapstore");
  auto b = small_build();
  b.map_sigma_m = 4;  // stated by the user: stored with the tiles
  const MapDatabase mem = build_map({{"world.tif", small_world()}}, b);
  const auto rep = build_map_store({{"world.tif", small_world()}}, b, tmp / "m.db");
  EXPECT_EQ(rep.tiles, 49);
  EXPECT_EQ(rep.reused, 0);
  ASSERT_TRUE(is_map_database(tmp / "m.db"));
  const MapDatabase db = load_map_store(tmp / "m.db");
  ASSERT_EQ(db.tiles.size(), mem.tiles.size());
  EXPECT_EQ(db.extractor, "sift");
  EXPECT_EQ(db.utm_zone, mem.utm_zone);
  for (std::size_t i = 0; i < db.tiles.size(); ++i) {
    const auto &a = db.tiles[i], &m = mem.tiles[i];
    EXPECT_EQ(a.rect, m.rect);
    EXPECT_LT((a.px_to_utm - m.px_to_utm).cwiseAbs().maxCoeff(), 1e-9);
    ASSERT_EQ(a.features.keypoints.size(), m.features.keypoints.size());
    // SIFT's descriptors are whole numbers 0..255: one byte each, exactly.
    EXPECT_EQ(cv::norm(a.features.descriptors, m.features.descriptors, cv::NORM_INF), 0.0);
    EXPECT_EQ(a.features.descriptors.type(), CV_32F);
    // Keypoints within the packing's steps (map_store.h): 1/254 px at 256 px tiles, 1/16 px
    // in size, 360/65535 degrees.
    for (std::size_t k = 0; k < m.features.keypoints.size(); ++k) {
      const cv::KeyPoint &p = a.features.keypoints[k], &q = m.features.keypoints[k];
      ASSERT_NEAR(p.pt.x, q.pt.x, 0.5 / 254 + 1e-4);
      ASSERT_NEAR(p.pt.y, q.pt.y, 0.5 / 254 + 1e-4);
      ASSERT_NEAR(p.size, q.size, 1 / 32.0 + 1e-4);
      ASSERT_NEAR(std::remainder(p.angle - q.angle, 360.0), 0.0, 180.0 / 65535 + 1e-3);
      ASSERT_EQ(p.response, q.response);
      ASSERT_EQ(p.octave, q.octave);
    }
    EXPECT_EQ(a.image.size(), m.rect.size());
  }
  // The R*Tree finds exactly the tiles whose extent meets a box.
  const Eigen::Vector2d c = mem.tiles[10].center_utm();
  const auto ids = query_map_store(tmp / "m.db", c.x() - 5, c.y() - 5, c.x() + 5, c.y() + 5);
  std::vector<int> expect;
  for (const auto& t : mem.tiles)
    if (t.bounds.max().x() >= c.x() - 5 && t.bounds.min().x() <= c.x() + 5 && t.bounds.max().y() >= c.y() - 5 &&
        t.bounds.min().y() <= c.y() + 5)
      expect.push_back(t.id);
  EXPECT_EQ(ids, expect);
  EXPECT_NE(describe_map_store(tmp / "m.db").find("tiles: 49"), std::string::npos);
  // The map's accuracy: stored, and the tile matcher's covariance uses it unless told otherwise.
  EXPECT_EQ(db.map_sigma_m, 4);
  EXPECT_NE(describe_map_store(tmp / "m.db").find("map_sigma_m: 4"), std::string::npos);
  auto shared = std::make_shared<const MapDatabase>(db);
  EXPECT_EQ(TileMatcher(shared, TileMatcherOptions{}).map_sigma_m(), 4);
  TileMatcherOptions exact;
  exact.map_sigma_m = 0;
  EXPECT_EQ(TileMatcher(shared, exact).map_sigma_m(), 0);
  MapDatabase unstated = mem;
  unstated.map_sigma_m = NAN;
  EXPECT_EQ(TileMatcher(std::make_shared<const MapDatabase>(std::move(unstated)), TileMatcherOptions{}).map_sigma_m(),
            kDefaultMapSigmaM);
}

// A raster whose alpha marks its left 300 px as no-data (an orthophoto's edge): each tile
// knows where it has data, in 8 px cells, and keeps it through the tile database. Tiles wholly
// on the data keep no cells (all of the tile).
TEST(MapStore, TilesKnowWhereTheRasterHasDataThroughTheDatabase) {
  testing::TempDir tmp("mapstore_alpha");
  const GeoRaster w = small_world();
  cv::Mat mask(w.image().size(), CV_8U, cv::Scalar(255));
  mask.colRange(0, 300).setTo(0);
  const GeoRaster edged(w.image(), mask, w.geotransform(), w.crs_wkt());
  const MapDatabase mem = build_map({{"edged.tif", edged}}, small_build());
  build_map_store({{"edged.tif", edged}}, small_build(), tmp / "m.db");
  const MapDatabase db = load_map_store(tmp / "m.db");
  ASSERT_EQ(db.tiles.size(), mem.tiles.size());
  int straddling = 0;
  for (std::size_t i = 0; i < db.tiles.size(); ++i) {
    const MapTile& t = db.tiles[i];
    EXPECT_EQ(cv::norm(t.data_cells, mem.tiles[i].data_cells, cv::NORM_INF), 0.0);
    const int x0 = t.rect.x, x1 = t.rect.x + t.rect.width;
    if (x0 >= 300) {
      EXPECT_TRUE(t.data_cells.empty()) << "tile " << i << " lies wholly on the data";
      EXPECT_DOUBLE_EQ(t.data_area_px2(), double(t.rect.area()));
      EXPECT_TRUE(t.has_data({-1, 100}, edged.image().size())) << "another tile's pixels: taken as data";
      continue;
    }
    EXPECT_FALSE(t.data_cells.empty());
    EXPECT_FALSE(t.has_data({5, 100}));
    // The per-pixel mask (the dense check's) says what has_data says, pixel for pixel.
    const cv::Mat m = t.data_mask();
    ASSERT_EQ(m.size(), t.rect.size());
    for (int y = 0; y < m.rows; y += 7)
      for (int x = 0; x < m.cols; ++x)
        ASSERT_EQ(m.at<unsigned char>(y, x) != 0, t.has_data(cv::Point2f(float(x), float(y)))) << x << ", " << y;
    if (x1 > 310) {
      ++straddling;
      EXPECT_TRUE(t.has_data({static_cast<float>(305 - x0), 100}));
      EXPECT_FALSE(t.has_data({static_cast<float>(295 - x0), 100}));
      EXPECT_NEAR(t.data_area_px2(), double(x1 - 300) * t.rect.height, 8.0 * t.rect.height);
    } else {
      EXPECT_EQ(t.data_area_px2(), 0.0);
    }
    EXPECT_FALSE(t.has_data({static_cast<float>(-x0 - 1), 100}, edged.image().size())) << "off the raster";
  }
  EXPECT_GT(straddling, 0);
}

// A map of several files (years, sources): one database, every file's tiles; a name twice or
// another UTM zone is refused with the file named.
TEST(MapStore, SeveralFilesMakeOneMap) {
  testing::TempDir tmp("mapfiles");
  const GeoRaster w = small_world();
  w.save_geotiff(tmp / "2016.tif");
  w.save_geotiff(tmp / "2018.tif");
  std::filesystem::create_directories(tmp / "other");
  w.save_geotiff(tmp / "other" / "2016.tif");
  const auto rasters = load_map_rasters(std::vector<std::filesystem::path>{tmp / "2016.tif", tmp / "2018.tif"});
  ASSERT_EQ(rasters.size(), 2u);
  EXPECT_EQ(rasters[1].name, "2018.tif");
  const MapDatabase db = build_map(rasters, small_build());
  ASSERT_EQ(db.sources.size(), 2u);
  EXPECT_EQ(db.tiles.size(), 98u);
  EXPECT_EQ(db.tiles.back().source, 1);
  try {
    load_map_rasters(std::vector<std::filesystem::path>{tmp / "2016.tif", tmp / "other" / "2016.tif"});
    FAIL() << "two sources named 2016.tif";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("already in this map"), std::string::npos) << e.what();
  }
}

// A map across a UTM zone boundary: one raster in zone 32 (11.985 E), one in zone 33
// (12.015 E, its own CRS). Both are tiled in the first one's zone, the second's extended past
// the edge; frames cut from the second localize to its truth, heading included.
TEST(MapStore, AMapAcrossAUtmZoneBoundaryLocalizesFramesOnBothSides) {
  sim::WorldOptions wo;
  wo.size_px = 768;
  wo.center_lat_deg = 47.0;
  wo.center_lon_deg = 11.985;
  const GeoRaster west = sim::generate_world(wo);
  wo.center_lon_deg = 12.015;
  wo.seed = 2;
  const GeoRaster east = sim::generate_world(wo);
  ASSERT_EQ(west.utm_zone(), 32);
  ASSERT_EQ(east.utm_zone(), 33);
  const MapDatabase db = build_map({{"west.tif", west}, {"east.tif", east}}, small_build(256, 600));
  EXPECT_EQ(db.utm_zone, 32);
  EXPECT_LT(db.max_affine_error_m, 0.01);
  TileMatcherOptions o;
  o.mode = "global";
  o.map_sigma_m = 0;
  TileMatcher m(std::make_shared<const MapDatabase>(db), o);
  sim::QueryOptions qo;
  qo.count = 6;
  qo.size_px = 256;
  FeatureOptions fo;
  fo.n_features = 1000;
  for (const GeoRaster* side : {&west, &east}) {
    int ok = 0;
    for (const auto& q : sim::make_queries(*side, qo)) {
      msg::Features f = FeatureExtractor(fo).extract(q.image);
      const LocalizeResult r = m.localize_global(f);
      if (r.pose.status != msg::FixStatus::kOk) continue;
      ++ok;
      const geo::LatLon truth = geo::from_utm(q.truth_utm);
      const geo::UtmCoord fix = geo::to_utm({r.pose.lat_deg, r.pose.lon_deg}, q.truth_utm.zone);
      EXPECT_LT(std::hypot(fix.easting_m - q.truth_utm.easting_m, fix.northing_m - q.truth_utm.northing_m), 1.0)
          << truth.lon_deg;
      EXPECT_LT(std::abs(std::remainder(r.pose.heading_deg - q.heading_deg, 360.0)), 1.0);
      EXPECT_EQ(r.pose.utm_zone, 32);
    }
    EXPECT_GE(ok, 5) << (side == &west ? "west" : "east");
  }
}

// A GDAL VRT mosaic of two halves, opened for windows (nothing read whole): the same tiles,
// pixels and features as the whole raster loaded in memory.
TEST(MapStore, AVrtMosaicReadByWindowsTilesAsTheWholeRaster) {
  testing::TempDir tmp("mapvrt");
  const GeoRaster w = small_world();
  w.save_geotiff(tmp / "whole.tif");
  w.crop(cv::Rect(0, 0, 512, 1024)).save_geotiff(tmp / "west.tif");
  w.crop(cv::Rect(512, 0, 512, 1024)).save_geotiff(tmp / "east.tif");
  ASSERT_EQ(std::system(("gdalbuildvrt -q " + (tmp / "m.vrt").string() + " " + (tmp / "west.tif").string() + " " +
                         (tmp / "east.tif").string())
                            .c_str()),
            0)
      << "gdalbuildvrt (gdal-bin, scripts/install-deps.sh)";
  const auto vrt = load_map_rasters(tmp / "m.vrt", true);
  ASSERT_EQ(vrt.size(), 1u);
  EXPECT_FALSE(vrt[0].raster.in_memory());
  EXPECT_THROW(vrt[0].raster.image(), Error);
  EXPECT_EQ(vrt[0].raster.width(), 1024);
  cv::Mat m;
  EXPECT_EQ(cv::norm(vrt[0].raster.read_window(cv::Rect(500, 300, 40, 30), &m), w.image()(cv::Rect(500, 300, 40, 30)),
                     cv::NORM_INF),
            0.0);
  EXPECT_EQ(cv::countNonZero(m), 40 * 30);
  EXPECT_THROW(vrt[0].raster.read_window(cv::Rect(1000, 0, 40, 30)), Error);
  // A folder of the two halves: two sources, named by the folder.
  std::filesystem::create_directories(tmp / "halves");
  std::filesystem::copy_file(tmp / "west.tif", tmp / "halves" / "west.tif");
  std::filesystem::copy_file(tmp / "east.tif", tmp / "halves" / "east.tif");
  const auto folder = load_map_rasters(tmp / "halves", true);
  ASSERT_EQ(folder.size(), 2u);
  EXPECT_EQ(folder[0].name, "halves/east.tif");
  EXPECT_EQ(folder[1].name, "halves/west.tif");
  EXPECT_FALSE(folder[1].raster.in_memory());
  EXPECT_EQ(build_map(folder, small_build()).tiles.size(), 2u * 21u);  // 3 x 7 tiles of 256 px in each half
  std::filesystem::create_directories(tmp / "empty");
  EXPECT_THROW(load_map_rasters(tmp / "empty"), Error);
  const MapDatabase a = build_map(vrt, small_build()), b = build_map(load_map_rasters(tmp / "whole.tif"), small_build());
  ASSERT_EQ(a.tiles.size(), b.tiles.size());
  for (std::size_t i = 0; i < a.tiles.size(); ++i) {
    ASSERT_EQ(a.tiles[i].rect, b.tiles[i].rect);
    ASSERT_EQ(cv::norm(a.tiles[i].image, b.tiles[i].image, cv::NORM_INF), 0.0) << i;
    ASSERT_EQ(cv::norm(a.tiles[i].features.descriptors, b.tiles[i].features.descriptors, cv::NORM_INF), 0.0) << i;
    ASSERT_LT((a.tiles[i].px_to_utm - b.tiles[i].px_to_utm).cwiseAbs().maxCoeff(), 1e-6);
  }
}

TEST(MapStore, AnInterruptedBuildResumesWhereItStopped) {
  testing::TempDir tmp("mapresume");
  const auto b = small_build();
  struct Stop {};
  try {
    MapStoreWrite w;
    w.progress = [](int done, int) {
      if (done >= 20) throw Stop{};  // as if the machine went down
    };
    build_map_store({{"world.tif", small_world()}}, b, tmp / "m.db", w);
    FAIL() << "the build was not interrupted";
  } catch (const Stop&) {
  }
  try {
    load_map_store(tmp / "m.db");
    FAIL() << "an unfinished database loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unfinished build"), std::string::npos) << e.what();
  }
  const auto rep = build_map_store({{"world.tif", small_world()}}, b, tmp / "m.db");
  EXPECT_GE(rep.reused, 20);
  EXPECT_LT(rep.reused, 49);
  const MapDatabase resumed = load_map_store(tmp / "m.db");
  const MapDatabase fresh = build_map({{"world.tif", small_world()}}, b);
  ASSERT_EQ(resumed.tiles.size(), fresh.tiles.size());
  for (std::size_t i = 0; i < fresh.tiles.size(); ++i)
    EXPECT_EQ(cv::norm(resumed.tiles[i].features.descriptors, fresh.tiles[i].features.descriptors, cv::NORM_INF), 0.0);

  // Other settings: refused with the difference named, unless forced.
  auto other = b;
  other.features.n_features = 300;
  try {
    build_map_store({{"world.tif", small_world()}}, other, tmp / "m.db");
    FAIL() << "a build with other settings reused the file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("n_features (file: 400, now: 300)"), std::string::npos) << e.what();
  }
  MapStoreWrite forced;
  forced.force = true;
  EXPECT_EQ(build_map_store({{"world.tif", small_world()}}, other, tmp / "m.db", forced).reused, 0);
}

TEST(MapStore, RefusesFilesThatAreNotTileDatabases) {
  testing::TempDir tmp("mapbad");
  tmp.write("x.db", "not sqlite at all");
  EXPECT_THROW(load_map_store(tmp / "x.db"), Error);
  EXPECT_THROW(build_map_store({{"w", small_world()}}, small_build(), tmp / "x.db"), Error);
  EXPECT_THROW(load_map_store(tmp / "missing.db"), Error);
}

// A database is opened, not loaded: the header at open, a tile when it is asked for, through
// an LRU cache that never holds more than its budget; the R*Tree answers as the in-memory map.
TEST(MapStore, OpensWithoutReadingATileAndKeepsItsCacheUnderBudget) {
  testing::TempDir tmp("mapstore_lazy");
  const auto b = small_build();
  const MapDatabase mem = build_map({{"world.tif", small_world()}}, b);
  build_map_store({{"world.tif", small_world()}}, b, tmp / "m.db");
  std::size_t one = 0;
  for (const auto& t : mem.tiles) {
    MapTile f = t;
    f.image.release();
    one = std::max(one, tile_memory_bytes(f));
  }
  MapStoreOptions o;
  o.cache_mb = 3.5 * one / 1e6;  // three tiles and a half
  const auto store = MapStore::open(tmp / "m.db", o);
  EXPECT_EQ(store->size(), 49);
  EXPECT_EQ(store->cache_stats().reads, 0);
  EXPECT_EQ(store->largest_tile_bytes(), one);
  EXPECT_EQ(store->info().utm_zone, mem.utm_zone);
  EXPECT_EQ(store->info().sources.size(), 1u);
  for (int round = 0; round < 2; ++round)
    for (int id = 0; id < store->size(); ++id) {
      const auto t = store->tile(id);
      ASSERT_EQ(t->id, id);
      ASSERT_EQ(t->features.keypoints.size(), mem.tiles[id].features.keypoints.size());
      ASSERT_EQ(cv::norm(t->features.descriptors, mem.tiles[id].features.descriptors, cv::NORM_INF), 0.0);
      EXPECT_TRUE(t->image.empty()) << "pixels are read apart, when asked for";
      EXPECT_LE(store->cache_stats().bytes, store->cache_stats().budget);
    }
  const auto c = store->cache_stats();
  EXPECT_EQ(c.reads, 98);  // three fit: every tile of a second pass in order is read again
  EXPECT_GE(c.evictions, 98 - 4);  // what stays is what fits
  const auto held = store->tile(48);  // the last one read: in the cache
  EXPECT_EQ(store->cache_stats().hits, 1);
  EXPECT_EQ(store->tile_image(48).size(), mem.tiles[48].rect.size());
  // The tile's own pixels (JPEG): far nearer them than another tile's.
  EXPECT_LT(cv::norm(store->tile_image(7), mem.tiles[7].image, cv::NORM_L1),
            0.5 * cv::norm(store->tile_image(7), mem.tiles[8].image, cv::NORM_L1));
  for (const Eigen::Vector2d& at : {mem.tiles[10].center_utm(), mem.tiles[0].bounds.min(), Eigen::Vector2d(0, 0)})
    for (double r : {0.0, 60.0, 300.0}) {
      const auto want = mem.tiles_near(at, r);
      EXPECT_EQ(store->tiles_near(at, r), want) << r;
    }
  EXPECT_THROW(store->tile(49), Error);
  EXPECT_THROW(store->tile(-1), Error);
  EXPECT_EQ(store->tile_header(10).rect, mem.tiles[10].rect);
}

TEST(MapStore, RefusesACacheBudgetBelowItsLargestTile) {
  testing::TempDir tmp("mapstore_budget");
  build_map_store({{"world.tif", small_world()}}, small_build(), tmp / "m.db");
  MapStoreOptions o;
  o.cache_mb = 0.01;
  try {
    MapStore::open(tmp / "m.db", o);
    FAIL() << "a cache smaller than one tile";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("more than cache_mb"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("give cache_mb at least"), std::string::npos) << e.what();
  }
}

// Descriptors are stored in a byte each: SIFT and ORB exactly, RootSIFT within half a step of
// its tile's largest value over 255 (the loss, measured: printed).
TEST(MapStore, StoresDescriptorsInAByteEach) {
  testing::TempDir tmp("mapstore_bytes");
  for (const char* kind : {"sift", "orb", "sift-root"}) {
    auto b = small_build(256, 300);
    b.features.kind = std::string(kind) == "orb" ? "orb" : "sift";
    b.features.rootsift = std::string(kind) == "sift-root";
    const MapDatabase mem = build_map({{"world.tif", small_world()}}, b);
    const auto file = tmp / (std::string(kind) + ".db");
    build_map_store({{"world.tif", small_world()}}, b, file);
    const MapDatabase db = load_map_store(file, false);
    double worst = 0, worst_rel = 0;
    std::size_t rows = 0, cols = 0;
    for (std::size_t i = 0; i < db.tiles.size(); ++i) {
      const cv::Mat &a = db.tiles[i].features.descriptors, &m = mem.tiles[i].features.descriptors;
      ASSERT_EQ(a.type(), m.type()) << kind;
      ASSERT_EQ(a.size(), m.size()) << kind;
      if (m.empty()) continue;
      double top = 0;
      cv::minMaxLoc(cv::abs(m), nullptr, &top);
      const double e = cv::norm(a, m, cv::NORM_INF);
      worst = std::max(worst, e);
      worst_rel = std::max(worst_rel, e / (top / 255));
      rows += m.rows, cols = m.cols;
    }
    std::printf("%s: %zu descriptors of %zu, largest error %.3g (%.2f steps)\n", kind, rows, cols, worst, worst_rel);
    if (std::string(kind) == "sift-root") {
      EXPECT_LE(worst_rel, 0.5 + 1e-3) << kind;
      EXPECT_GT(worst, 0) << "RootSIFT is not whole numbers";
    } else {
      EXPECT_EQ(worst, 0.0) << kind;
    }
    // One byte a value, 16 bytes a keypoint.
    const std::string info = describe_map_store(file);
    const std::size_t kp = info.find("keypoints "), de = info.find("descriptors ", kp);
    ASSERT_NE(kp, std::string::npos) << info;
    EXPECT_EQ(std::stoull(info.substr(kp + 10)), rows * kPackedKeypointBytes) << info;
    EXPECT_EQ(std::stoull(info.substr(de + 12)), rows * cols) << info;
  }
}

// A database of format 1 (28-byte keypoints, descriptors in their own type, no global index),
// written as skyfix wrote them: it opens and reads the same tiles, its global search falls back
// to the vote, and `db index` (index_map_store) gives it a global index.
TEST(MapStore, ReadsAFormat1DatabaseAndIndexesIt) {
  testing::TempDir tmp("mapstore_v1");
  const MapDatabase mem = build_map({{"world.tif", small_world()}}, small_build());
  const auto file = tmp / "old.db";
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
    auto exec = [&](const std::string& sql) { ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sql; };
    exec("CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);"
         "CREATE TABLE sources(id INTEGER PRIMARY KEY, name TEXT NOT NULL, width INTEGER, height INTEGER);"
         "CREATE TABLE tiles(id INTEGER PRIMARY KEY, source INTEGER NOT NULL, x INTEGER, y INTEGER, w INTEGER, h INTEGER,"
         " affine BLOB NOT NULL, gsd_m REAL, extractor TEXT, n_features INTEGER, keypoints BLOB, desc_type INTEGER,"
         " desc_cols INTEGER, descriptors BLOB, image BLOB, data_cells BLOB);"
         "CREATE VIRTUAL TABLE tile_rtree USING rtree(id, min_e, max_e, min_n, max_n);");
    for (const auto& [k, v] : std::map<std::string, std::string>{
             {"format", "1"}, {"utm_zone", std::to_string(mem.utm_zone)}, {"north", "1"}, {"extractor", "sift"},
             {"tile_px", "256"}, {"overlap", "0.5"}, {"features", "sift"}, {"keep_images", "0"}, {"complete", "1"},
             {"tiles", "49"}})
      exec("INSERT INTO meta VALUES ('" + k + "', '" + v + "')");
    exec("INSERT INTO sources VALUES (0, 'world.tif', 1024, 1024)");
    sqlite3_stmt* s = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db, "INSERT INTO tiles VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,NULL,NULL)", -1, &s, nullptr), SQLITE_OK);
    exec("BEGIN");
    for (const auto& t : mem.tiles) {
      std::vector<unsigned char> kp(t.features.keypoints.size() * 28);
      for (std::size_t i = 0; i < t.features.keypoints.size(); ++i) {
        const auto& k = t.features.keypoints[i];
        const float f[5] = {k.pt.x, k.pt.y, k.size, k.angle, k.response};
        const std::int32_t n[2] = {k.octave, k.class_id};
        std::memcpy(&kp[i * 28], f, 20);
        std::memcpy(&kp[i * 28 + 20], n, 8);
      }
      double aff[6];
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 3; ++c) aff[r * 3 + c] = t.px_to_utm(r, c);
      const cv::Mat& d = t.features.descriptors;
      sqlite3_bind_int(s, 1, t.id), sqlite3_bind_int(s, 2, 0), sqlite3_bind_int(s, 3, t.rect.x);
      sqlite3_bind_int(s, 4, t.rect.y), sqlite3_bind_int(s, 5, t.rect.width), sqlite3_bind_int(s, 6, t.rect.height);
      sqlite3_bind_blob(s, 7, aff, sizeof aff, SQLITE_TRANSIENT), sqlite3_bind_double(s, 8, t.gsd_m);
      sqlite3_bind_text(s, 9, "sift", -1, SQLITE_TRANSIENT);
      sqlite3_bind_int(s, 10, static_cast<int>(t.features.keypoints.size()));
      sqlite3_bind_blob(s, 11, kp.data(), static_cast<int>(kp.size()), SQLITE_TRANSIENT);
      sqlite3_bind_int(s, 12, d.type()), sqlite3_bind_int(s, 13, d.cols);
      sqlite3_bind_blob(s, 14, d.data, static_cast<int>(d.total() * d.elemSize()), SQLITE_TRANSIENT);
      ASSERT_EQ(sqlite3_step(s), SQLITE_DONE);
      sqlite3_reset(s);
      exec("INSERT INTO tile_rtree VALUES (" + std::to_string(t.id) + ", " + std::to_string(t.bounds.min().x()) + ", " +
           std::to_string(t.bounds.max().x()) + ", " + std::to_string(t.bounds.min().y()) + ", " +
           std::to_string(t.bounds.max().y()) + ")");
    }
    exec("COMMIT");
    sqlite3_finalize(s);
    sqlite3_close(db);
  }
  {
    const auto store = MapStore::open(file);
    EXPECT_EQ(store->format(), 1);
    EXPECT_EQ(store->size(), 49);
    for (int id : {0, 24, 48}) {
      const auto t = store->tile(id);
      ASSERT_EQ(t->features.keypoints.size(), mem.tiles[id].features.keypoints.size());
      EXPECT_EQ(t->features.keypoints.back().pt, mem.tiles[id].features.keypoints.back().pt);  // 28 bytes: exact
      EXPECT_EQ(cv::norm(t->features.descriptors, mem.tiles[id].features.descriptors, cv::NORM_INF), 0.0);
    }
    EXPECT_EQ(store->global_index(), nullptr);
    EXPECT_EQ(TileMatcher(store, TileMatcherOptions{}).ranking(), "vote");
    EXPECT_NE(describe_map_store(file).find("global_index: none"), std::string::npos);
  }
  index_map_store(file);
  const auto store = MapStore::open(file);
  ASSERT_NE(store->global_index(), nullptr);
  EXPECT_EQ(store->global_index()->index.tiles(), 49);
  EXPECT_EQ(TileMatcher(store, TileMatcherOptions{}).ranking(), "codes");
  EXPECT_EQ(store->format(), 1) << "the tiles are kept as they are";
}

// The kidnapped case on an opened database: tiles ranked by the global index, read on demand,
// and the same frames localized as with the whole map in memory and its descriptor vote.
TEST(TileMatcher, GlobalSearchOnAnOpenedDatabaseRanksByItsIndexAndLocalizes) {
  testing::TempDir tmp("mapstore_global");
  const auto b = small_build(256, 600);
  build_map_store({{"world.tif", small_world()}}, b, tmp / "m.db");
  MapStoreOptions so;
  so.cache_mb = 16;
  const auto store = MapStore::open(tmp / "m.db", so);
  TileMatcherOptions o;
  o.mode = "global";
  TileMatcher opened(store, o);
  ASSERT_EQ(opened.ranking(), "codes");
  TileMatcher loaded(std::make_shared<const MapDatabase>(load_map_store(tmp / "m.db")), o);
  ASSERT_EQ(loaded.ranking(), "vote");
  sim::QueryOptions qo;
  qo.count = 12;
  qo.size_px = 256;
  const auto queries = sim::make_queries(small_world(), qo);
  FeatureOptions fo;
  fo.n_features = 1000;
  int ok_opened = 0, ok_loaded = 0;
  for (const auto& q : queries) {
    msg::Features f = FeatureExtractor(fo).extract(q.image);
    f.image.pixels = q.image;
    const LocalizeResult a = opened.localize_global(f), m = loaded.localize_global(f);
    const auto within = [&](const LocalizeResult& r) {
      return r.pose.status == msg::FixStatus::kOk &&
             std::hypot(r.pose.east_m - q.truth_utm.easting_m, r.pose.north_m - q.truth_utm.northing_m) < 2.0;
    };
    ok_opened += within(a), ok_loaded += within(m);
    EXPECT_FALSE(a.pose.status == msg::FixStatus::kOk && !within(a)) << "a false fix";
    EXPECT_LE(a.candidates.size(), static_cast<std::size_t>(o.candidates) * (1 + f.levels.size()));
    if (a.pose.status == msg::FixStatus::kOk) {
      ASSERT_TRUE(a.map_tile) << "the fix carries its tile";
    }
  }
  std::printf("localized: %d of %zu by the index, %d by the vote\n", ok_opened, queries.size(), ok_loaded);
  EXPECT_GE(ok_opened, ok_loaded - 1);
  EXPECT_GE(ok_opened, 10);
  EXPECT_LE(store->cache_stats().bytes, store->cache_stats().budget);
  o.retrieval = "codes";
  EXPECT_THROW(TileMatcher(std::make_shared<const MapDatabase>(load_map_store(tmp / "m.db")), o), Error);
}

// A build in parts (db build --shard K/N, as a job array runs it) merges into the map a
// one-process build makes: the same tiles, features and pixels, and the same global index.
// Refused with what is wrong: a part opened as a map, a part missing, given twice, unfinished,
// or built with other settings. An interrupted part resumes.
TEST(MapStore, AShardedBuildMergesIntoTheMapOfOneProcess) {
  testing::TempDir tmp("mapstore_shards");
  const auto b = small_build(256, 300);
  const std::vector<NamedRaster> world{{"world.tif", small_world()}};
  build_map_store(world, b, tmp / "whole.db");
  std::vector<std::filesystem::path> parts;
  int tiles = 0;
  for (int k = 0; k < 3; ++k) {
    MapStoreWrite w;
    w.shard = k, w.shards = 3;
    parts.push_back(tmp / ("part-" + std::to_string(k) + ".db"));
    if (k == 1) {  // interrupted, then resumed
      struct Stop {};
      MapStoreWrite stop = w;
      stop.progress = [](int done, int) {
        if (done >= 5) throw Stop{};
      };
      EXPECT_THROW(build_map_store(world, b, parts.back(), stop), Stop);
      try {
        merge_map_stores(parts, tmp / "m.db");
        FAIL() << "merged an unfinished part";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("part 1/3 is unfinished"), std::string::npos) << e.what();
      }
      const auto rep = build_map_store(world, b, parts.back(), w);
      EXPECT_GE(rep.reused, 5);
      tiles += rep.tiles;
    } else {
      tiles += build_map_store(world, b, parts.back(), w).tiles;
    }
  }
  EXPECT_EQ(tiles, 49);
  try {
    MapStore::open(parts[0]);
    FAIL() << "a part opened as a map";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("skyfix db merge"), std::string::npos) << e.what();
  }
  auto refused = [&](const std::vector<std::filesystem::path>& p, const std::string& why) {
    try {
      merge_map_stores(p, tmp / "bad.db");
      ADD_FAILURE() << "merged: " << why;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
    EXPECT_FALSE(std::filesystem::exists(tmp / "bad.db"));
  };
  refused({parts[0], parts[2]}, "part 1/3 is missing");
  refused({parts[0], parts[1], parts[1], parts[2]}, "given twice");
  refused({parts[0], tmp / "whole.db"}, "a whole map, not a part");
  {
    auto other = b;
    other.features.n_features = 250;
    MapStoreWrite w;
    w.shard = 1, w.shards = 3;
    build_map_store(world, other, tmp / "other-1.db", w);
    refused({parts[0], tmp / "other-1.db", parts[2]}, "n_features (250 against 300)");
  }

  const auto r = merge_map_stores({parts[2], parts[0], parts[1]}, tmp / "m.db");
  EXPECT_EQ(r.tiles, 49);
  const MapDatabase merged = load_map_store(tmp / "m.db"), whole = load_map_store(tmp / "whole.db");
  ASSERT_EQ(merged.tiles.size(), whole.tiles.size());
  EXPECT_EQ(r.features, whole.feature_count());
  for (std::size_t i = 0; i < whole.tiles.size(); ++i) {
    const MapTile &a = merged.tiles[i], &w = whole.tiles[i];
    ASSERT_EQ(a.rect, w.rect);
    ASSERT_EQ(a.features.keypoints.size(), w.features.keypoints.size());
    ASSERT_EQ(cv::norm(a.features.descriptors, w.features.descriptors, cv::NORM_INF), 0.0);
    ASSERT_EQ(cv::norm(a.image, w.image, cv::NORM_INF), 0.0);
  }
  EXPECT_EQ(merged.max_affine_error_m, whole.max_affine_error_m);
  const auto ms = MapStore::open(tmp / "m.db"), ws = MapStore::open(tmp / "whole.db");
  EXPECT_EQ(ms->largest_tile_bytes(), ws->largest_tile_bytes());
  ASSERT_NE(ms->global_index(), nullptr);
  EXPECT_EQ(ms->global_index()->index.entries(), ws->global_index()->index.entries());
  EXPECT_EQ(ms->global_index()->vocabulary.serialize(), ws->global_index()->vocabulary.serialize());
  EXPECT_EQ(ms->global_index()->rank(whole.tiles[20].features, 5), ws->global_index()->rank(whole.tiles[20].features, 5));
  EXPECT_THROW(merge_map_stores(parts, tmp / "m.db"), Error) << "an existing --out without force";
}

// The predicted covariance of a mapped point matches the spread of least-squares fits over
// noisy correspondences (Monte Carlo).
TEST(MappedPointCovariance, MatchesMonteCarlo) {
  const cv::Matx33d H(0.9, -0.3, 40, 0.25, 1.1, -20, 1e-4, -2e-4, 1);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 400);
  std::normal_distribution<double> n(0, 1.0);
  std::vector<cv::Point2f> from;
  for (int i = 0; i < 60; ++i) from.emplace_back(float(u(rng)), float(u(rng)));
  const cv::Point2d at(200, 150);
  std::vector<Eigen::Vector2d> mapped;
  Eigen::Matrix2d predicted = Eigen::Matrix2d::Zero();
  const int trials = 400;
  for (int k = 0; k < trials; ++k) {
    std::vector<cv::Point2f> to;
    for (const auto& p : from) {
      const cv::Vec3d v = H * cv::Vec3d(p.x, p.y, 1);
      to.emplace_back(float(v[0] / v[2] + n(rng)), float(v[1] / v[2] + n(rng)));
    }
    const cv::Matx33d Hf(cv::findHomography(from, to, 0));
    const cv::Vec3d v = Hf * cv::Vec3d(at.x, at.y, 1);
    mapped.emplace_back(v[0] / v[2], v[1] / v[2]);
    predicted += mapped_point_covariance(Hf, from, to, std::vector<unsigned char>(from.size(), 1), at) / trials;
  }
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& m : mapped) mean += m / trials;
  Eigen::Matrix2d empirical = Eigen::Matrix2d::Zero();
  for (const auto& m : mapped) empirical += (m - mean) * (m - mean).transpose() / (trials - 1);
  EXPECT_NEAR(predicted(0, 0), empirical(0, 0), 0.2 * empirical(0, 0));
  EXPECT_NEAR(predicted(1, 1), empirical(1, 1), 0.2 * empirical(1, 1));
}

struct Rendered {
  msg::Features features;
  Eigen::Vector3d position;
  double heading_deg;
};

// A frame of the small world from a downward pinhole camera at `pos` (ENU about the map
// centre) on a vehicle with attitude (yaw = compass heading, pitch, roll).
Rendered render(const Eigen::Vector3d& pos, double heading_deg, int features = 1500, double pitch_deg = 0,
               Eigen::Quaterniond* q_world_camera = nullptr, double roll_deg = 0) {
  static auto map = std::make_shared<const GeoRaster>(small_world());
  static auto cam = PinholeCamera::make(640, 480, 500, 500, 319.5, 239.5, {});
  const sim::Renderer r(map, cam);
  sim::CameraPose pose;
  pose.position = pos;
  pose.q_world_camera = geo::attitude_from_ypr_deg(heading_deg, pitch_deg, roll_deg) * sim::downward_camera_mount();
  if (q_world_camera) *q_world_camera = pose.q_world_camera;
  FeatureOptions fo;
  fo.n_features = features;
  return {FeatureExtractor(fo).extract(r.render(pose)), pos, heading_deg};
}

TEST(TileMatcher, AltitudeFromScaleHeadingAndPositionOfARenderedFrame) {
  auto db = std::make_shared<const MapDatabase>(build_map({{"world", small_world()}}, small_build(512, 2000)));
  TileMatcherOptions o;
  o.mode = "global";
  o.focal_px = 500;
  o.ground_alt_m = 400;  // the simulator's default ground height
  o.map_sigma_m = 0;     // the simulated world is exact: the covariance is the fit's alone
  TileMatcher m(db, o);
  TileMatcherOptions with_map_error = o;
  with_map_error.map_sigma_m = 3;
  TileMatcher m3(db, with_map_error);
  // ENU about the map centre -> UTM: the map centre is pixel (511.5, 511.5).
  const geo::UtmCoord c = small_world().pixel_to_utm({511.5, 511.5}, db->utm_zone);
  for (const auto& [pos, heading] : {std::pair{Eigen::Vector3d(20, -30, 100), 35.0},
                                     std::pair{Eigen::Vector3d(-60, 40, 140), 250.0}}) {
    const Rendered f = render(pos, heading);
    const LocalizeResult r = m.localize(f.features, 0);
    ASSERT_EQ(r.pose.status, msg::FixStatus::kOk) << r.pose.reason;
    EXPECT_NEAR(r.pose.east_m, c.easting_m + pos.x(), 0.5);
    EXPECT_NEAR(r.pose.north_m, c.northing_m + pos.y(), 0.5);
    EXPECT_NEAR(r.pose.alt_m - 400, pos.z(), 0.02 * pos.z());  // altitude above ground from scale
    EXPECT_NEAR(std::remainder(r.pose.heading_deg - heading, 360.0), 0.0, 1.0);
    EXPECT_GT(r.pose.inliers, 50);
    // A fit of many good inliers: a small covariance, positive definite.
    const Eigen::Matrix2d cov = r.pose.covariance_enu.topLeftCorner<2, 2>();
    EXPECT_GT(cov.determinant(), 0);
    EXPECT_LT(std::sqrt(cov.trace()), 0.5);
    // The height above ground from scale, on the stated ground; the altitude's variance is
    // altitude_sigma_rel of that height and the stated ground's own.
    EXPECT_NEAR(r.pose.agl_m, r.pose.alt_m - 400, 1e-9);
    EXPECT_EQ(r.pose.ground_source, "stated");
    EXPECT_EQ(r.pose.ground_alt_m, 400);
    EXPECT_NEAR(std::sqrt(r.pose.covariance_enu(2, 2)), std::hypot(o.altitude_sigma_rel * r.pose.agl_m, o.ground_sigma_m),
                1e-9);
    // A map with 3 m of absolute error: the same fit, and the map's variance on each axis.
    const LocalizeResult r3 = m3.localize(f.features, 0);
    ASSERT_EQ(r3.pose.status, msg::FixStatus::kOk) << r3.pose.reason;
    const Eigen::Matrix2d cov3 = r3.pose.covariance_enu.topLeftCorner<2, 2>();
    EXPECT_NEAR(cov3(0, 0), cov(0, 0) + 9, 1e-9);
    EXPECT_NEAR(cov3(1, 1), cov(1, 1) + 9, 1e-9);
    EXPECT_NEAR(cov3(0, 1), cov(0, 1), 1e-12);
  }
}

// A pitched camera sees the ground ahead: the frame centre is h tan(pitch) from the point
// below the camera; with the attitude the reported point is the nadir.
TEST(TileMatcher, ReportsTheNadirWhenTheAttitudeIsKnown) {
  auto db = std::make_shared<const MapDatabase>(build_map({{"world", small_world()}}, small_build(512, 2000)));
  const geo::UtmCoord c = small_world().pixel_to_utm({511.5, 511.5}, db->utm_zone);
  Eigen::Quaterniond q;
  const Eigen::Vector3d pos(10, -20, 100);
  const Rendered f = render(pos, 0, 1500, 10, &q);  // heading north, nose up 10 degrees
  TileMatcherOptions o;
  o.mode = "global";
  o.max_perspective = 0.5;
  TileMatcher m(db, o);
  const LocalizeResult centre = m.localize(f.features, 0);
  ASSERT_EQ(centre.pose.status, msg::FixStatus::kOk) << centre.pose.reason;
  const auto nadir = nadir_pixel(q, 500, 500, 319.5, 239.5);
  ASSERT_TRUE(nadir.has_value());
  const LocalizeResult below = m.localize(f.features, 0, std::nullopt, nadir);
  ASSERT_EQ(below.pose.status, msg::FixStatus::kOk) << below.pose.reason;
  EXPECT_NEAR(below.pose.east_m, c.easting_m + pos.x(), 0.5);
  EXPECT_NEAR(below.pose.north_m, c.northing_m + pos.y(), 0.5);
  // The frame centre lies 100 tan(10 deg) = 17.6 m ahead (north) of the nadir.
  EXPECT_NEAR(centre.pose.north_m - below.pose.north_m, 100 * std::tan(10 * M_PI / 180), 0.5);
}

// The camera's tilt from the frame -> ground homography (plane_pose.h): pitch and roll of the
// vehicle, against the attitude the frame was rendered with.
TEST(TileMatcher, PitchAndRollFromTheHomographyOfATiltedFrame) {
  auto db = std::make_shared<const MapDatabase>(build_map({{"world", small_world()}}, small_build(512, 2000)));
  TileMatcherOptions o;
  o.mode = "global";
  o.focal_px = 500;
  o.max_perspective = 0.5;
  o.max_anisotropy = 2;
  TileMatcher m(db, o);
  struct Case {
    double heading, pitch, roll;
  };
  // Four attitudes at three places each: the error is the texture's (0.0-0.6 degrees).
  double sum2 = 0;
  int n = 0;
  for (const Case& k : {Case{35, 0, 0}, Case{0, 10, 0}, Case{120, -6, 8}, Case{300, 4, -12}})
    for (double dx : {-40.0, 0.0, 30.0}) {
      Eigen::Quaterniond q;
      const Rendered f = render({10 + dx, -20 + dx / 2, 100 - dx / 2}, k.heading, 1500, k.pitch, &q, k.roll);
      const LocalizeResult r = m.localize(f.features, 0);
      ASSERT_EQ(r.pose.status, msg::FixStatus::kOk) << r.pose.reason;
      EXPECT_NEAR(r.pose.pitch_deg, k.pitch, 0.75) << k.heading << " " << k.pitch << " " << k.roll << " " << dx;
      EXPECT_NEAR(r.pose.roll_deg, k.roll, 0.75) << k.heading << " " << k.pitch << " " << k.roll << " " << dx;
      sum2 += std::pow(r.pose.pitch_deg - k.pitch, 2) + std::pow(r.pose.roll_deg - k.roll, 2);
      n += 2;
      ASSERT_TRUE(r.q_world_camera);
      // The camera's yaw is the reported heading (grid against true north: under 1 degree here).
      const double yaw = geo::ypr_deg_from_attitude(*r.q_world_camera * sim::downward_camera_mount().conjugate()).x();
      EXPECT_NEAR(std::remainder(yaw - k.heading, 360.0), 0, 1.0);
    }
  const double rms = std::sqrt(sum2 / n);
  std::printf("pitch and roll from the homography: RMS error %.3f deg over %d angles\n", rms, n);
  EXPECT_LT(rms, 0.3);
  // Without a focal length there is no pose to decompose.
  TileMatcherOptions no_focal = o;
  no_focal.focal_px = 0;
  const LocalizeResult r = TileMatcher(db, no_focal).localize(render({0, 0, 100}, 0).features, 0);
  ASSERT_EQ(r.pose.status, msg::FixStatus::kOk) << r.pose.reason;
  EXPECT_TRUE(std::isnan(r.pose.pitch_deg));
  EXPECT_FALSE(r.q_world_camera);
}

TEST(TileMatcher, TracksNearThePriorAndRecoversWithGlobalSearch) {
  auto db = std::make_shared<const MapDatabase>(build_map({{"world", small_world()}}, small_build(256, 600)));
  const geo::UtmCoord c = small_world().pixel_to_utm({511.5, 511.5}, db->utm_zone);
  const Rendered a = render({0, 0, 60}, 10), b = render({5, 3, 60}, 12);
  TileMatcherOptions o;
  o.mode = "recovery";
  o.track_max_tiles = 3;
  TileMatcher m(db, o);
  const LocalizeResult first = m.localize(a.features, 0.0);
  ASSERT_EQ(first.pose.status, msg::FixStatus::kOk) << first.pose.reason;
  EXPECT_EQ(first.search, "global");  // no prior yet
  const LocalizeResult second = m.localize(b.features, 0.1);
  ASSERT_EQ(second.pose.status, msg::FixStatus::kOk) << second.pose.reason;
  EXPECT_EQ(second.search, "tracking");  // its own last fix is the prior
  EXPECT_LE(second.candidates.size(), 3u);
  EXPECT_NEAR(second.pose.east_m, c.easting_m + 5, 0.5);

  // A prior 200 m off: tracking finds nothing there, recovery searches globally.
  const PositionPrior wrong{c.easting_m + 200, c.northing_m - 200, 5};
  const LocalizeResult rec = m.localize(b.features, 0.2, wrong);
  ASSERT_EQ(rec.pose.status, msg::FixStatus::kOk) << rec.pose.reason;
  EXPECT_EQ(rec.search, "global");
  EXPECT_NEAR(rec.pose.north_m, c.northing_m + 3, 0.5);

  // Tracking mode does not fall back.
  o.mode = "tracking";
  TileMatcher t(db, o);
  EXPECT_NE(t.localize(b.features, 0, wrong).pose.status, msg::FixStatus::kOk);
  EXPECT_EQ(t.localize(b.features, 0).pose.reason, "tracking mode without a prior");
}

TEST(TileMatcher, GatesRejectWithTheirReason) {
  auto db = std::make_shared<const MapDatabase>(build_map({{"world", small_world()}}, small_build(256, 600)));
  const Rendered a = render({0, 0, 60}, 10);
  TileMatcherOptions o;
  o.mode = "global";
  o.min_inliers = 100000;
  const LocalizeResult r = TileMatcher(db, o).localize(a.features, 0);
  EXPECT_EQ(r.pose.status, msg::FixStatus::kRejected);
  EXPECT_NE(r.pose.reason.find("min_inliers"), std::string::npos) << r.pose.reason;
  o.min_inliers = 20;
  o.max_scale = 0.3;  // the frame is 0.24 map px per frame px at 60 m: allowed
  o.min_scale = 0.29;
  const LocalizeResult s = TileMatcher(db, o).localize(a.features, 0);
  EXPECT_EQ(s.pose.status, msg::FixStatus::kRejected);
  EXPECT_NE(s.pose.reason.find("scale"), std::string::npos) << s.pose.reason;
  // Features of another kind are refused with what to do.
  FeatureOptions orb;
  orb.kind = "orb";
  const msg::Features of = FeatureExtractor(orb).extract(small_world().image()(cv::Rect(0, 0, 300, 300)));
  try {
    TileMatcher(db, TileMatcherOptions{}).localize(of, 0);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--features"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace skyfix
