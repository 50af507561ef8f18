// Elevation models: vertical datums stated or refused, NoData, coverage, ray intersection.
#include "skyfix/sensors/map/dem.h"

#include <gdal_priv.h>
#include <gtest/gtest.h>

#include <cmath>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

// A 100 x 80 Float32 GeoTIFF in UTM 32N on 10 m posts, height = 300 + 0.1 x + 0.05 y (metres
// east / south of its corner), NoData at post (20, 30); `datum` as its metadata item when set.
std::filesystem::path write_dem(const std::filesystem::path& file, const char* datum) {
  ensure_gdal_registered();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  std::unique_ptr<GDALDataset> ds(drv->Create(file.c_str(), 100, 80, 1, GDT_Float32, nullptr));
  double gt[6] = {500000, 10, 0, 5200000, 0, -10};
  ds->SetGeoTransform(gt);
  ds->SetProjection(crs_wkt_from_epsg(32632).c_str());
  if (datum) ds->SetMetadataItem("SKYFIX_VERTICAL_DATUM", datum);
  std::vector<float> v(100 * 80);
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 100; ++x) v[y * 100 + x] = static_cast<float>(300 + 0.1 * (x * 10 + 5) + 0.05 * (y * 10 + 5));
  v[30 * 100 + 20] = -32768;
  ds->GetRasterBand(1)->SetNoDataValue(-32768);
  if (ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, 100, 80, v.data(), 100, 80, GDT_Float32, 0, 0) != CE_None)
    throw Error("write");
  return file;
}

TEST(Dem, AFileThatStatesNoVerticalDatumIsRefusedWithWhatToSet) {
  testing::TempDir dir("dem");
  const auto f = write_dem(dir.path() / "srtm.tif", nullptr);
  try {
    Dem::load(DemSpec{f});
    FAIL() << "loaded a DEM of unknown datum";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("dem_datum"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("srtm.tif"), std::string::npos) << e.what();
  }
  // Orthometric needs the geoid's height.
  EXPECT_THROW(Dem::load(DemSpec{f, "orthometric"}), Error);
  const Dem ortho = Dem::load(DemSpec{f, "orthometric", 47.5});
  const Dem ell = Dem::load(DemSpec{f, "ellipsoidal"});
  const geo::LatLon p = geo::from_utm({500305, 5199795, 32, true});  // x = 305 m, y = 205 m from the corner
  ASSERT_TRUE(ell.height(p).has_value());
  EXPECT_NEAR(*ell.height(p), 300 + 0.1 * 305 + 0.05 * 205, 1e-3);
  EXPECT_NEAR(*ortho.height(p) - *ell.height(p), 47.5, 1e-9);
  EXPECT_NE(ortho.datum_note().find("orthometric"), std::string::npos);
}

TEST(Dem, StatedDatumNoDataAndCoverage) {
  testing::TempDir dir("dem");
  const Dem dem = Dem::load(DemSpec{write_dem(dir.path() / "dsm.tif", "ellipsoidal")});
  EXPECT_NE(dem.datum_note().find("stated"), std::string::npos);
  // The NoData post leaves the cells around it uncovered, not at -32768.
  EXPECT_FALSE(dem.height_crs({500000 + 205, 5200000 - 305}).has_value());
  EXPECT_TRUE(dem.height_crs({500000 + 405, 5200000 - 305}).has_value());
  EXPECT_GT(dem.min_height(), 290);
  // Coverage: all of a box inside, half of one that straddles the east edge, none outside.
  const geo::LatLon a = geo::from_utm({500100, 5199300, 32, true}), b = geo::from_utm({500600, 5199800, 32, true});
  EXPECT_NEAR(dem.coverage(a, b), 1.0, 0.01);
  const geo::LatLon c = geo::from_utm({500500, 5199300, 32, true}), d = geo::from_utm({501500, 5199800, 32, true});
  EXPECT_NEAR(dem.coverage(c, d), 0.5, 0.1);
  const geo::LatLon e = geo::from_utm({510000, 5199300, 32, true}), f = geo::from_utm({511000, 5199800, 32, true});
  EXPECT_EQ(dem.coverage(e, f), 0);
  // Saved and loaded again: the same heights, the datum stated.
  dem.save(dir.path() / "again.tif");
  const Dem again = Dem::load(DemSpec{dir.path() / "again.tif"});
  EXPECT_NEAR(*again.height_crs({500555, 5199555}), *dem.height_crs({500555, 5199555}), 1e-3);
}

TEST(Dem, RaysMeetTheGroundWhereItIs) {
  testing::TempDir dir("dem");
  const Dem dem = Dem::load(DemSpec{write_dem(dir.path() / "dsm.tif", "ellipsoidal")});
  for (const Eigen::Vector3d& dir3 : {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(0.3, -0.2, -1), Eigen::Vector3d(-0.6, 0.1, -1)}) {
    const Eigen::Vector3d o(500500, 5199600, 700);  // 250-400 m above the ground: every ray lands on the DEM
    const auto g = dem.intersect(o, dir3.normalized());
    ASSERT_TRUE(g.has_value());
    EXPECT_NEAR(g->z(), *dem.height_crs(g->head<2>()), 1e-3);
    // On the ray.
    EXPECT_LT(((*g - o).normalized() - dir3.normalized()).norm(), 1e-9);
  }
  EXPECT_FALSE(dem.intersect({500500, 5199600, 1200}, {0, 0, 1}).has_value());     // looking up
  EXPECT_FALSE(dem.intersect({400000, 5199600, 1200}, {0, 0, -1}).has_value());    // off the DEM
}

}  // namespace
}  // namespace skyfix
