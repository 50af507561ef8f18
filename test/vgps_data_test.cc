// The shipped visual GPS configs on real data, run as users run them.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <map>

#include "skyfix/core/geo/geodesy.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/test/kit/data.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

using testing::sh;

// Query 0 is a real UAV photo of another season over the map; query 1 lies elsewhere. Ground
// truth: queries/queries.txt (lon lat). A fix must never be false: query 1 is rejected, and
// query 0, when it is reported, is within 5 m.
void expect_aero_vloc_never_false(const CsvTable& f, const CsvTable& truth) {
  ASSERT_EQ(f.rows(), 2u);
  EXPECT_EQ(f.cell(0, f.column("image")), "0.jpg");
  if (f.cell(0, f.column("status")) == "ok") {
    const geo::LatLon t{std::stod(truth.cell(0, truth.column("lat"))), std::stod(truth.cell(0, truth.column("lon")))};
    const geo::UtmCoord a = geo::to_utm(t), b = geo::to_utm({std::stod(f.cell(0, f.column("lat"))),
                                                              std::stod(f.cell(0, f.column("lon")))}, a.zone);
    const double err = std::hypot(a.easting_m - b.easting_m, a.northing_m - b.northing_m);
    std::printf("aero-vloc query 0: %.2f m from its ground truth, %s inliers\n", err, f.cell(0, f.column("inliers")).c_str());
    EXPECT_LT(err, 5.0);
  } else {
    std::printf("aero-vloc query 0: %s (%s)\n", f.cell(0, f.column("status")).c_str(), f.cell(0, f.column("reason")).c_str());
  }
  EXPECT_NE(f.cell(1, f.column("status")), "ok") << "query 1 is outside the map";
}

TEST(VgpsData, AeroVlocHandTunedConfigGivesNoFalseFixAndRejectsTheOutsideQuery) {
  SKYFIX_REQUIRE_DATA(dir, "aero-vloc");
  testing::TempDir tmp("vgps_aero");
  std::string out;
  const int rc = sh(std::string(SKYFIX_BIN_DIR) + "/skyfix run " + SKYFIX_SOURCE_DIR +
                        "/configs/data/aero-vloc-vgps.toml --set camera.path=" + (dir / "queries").string() +
                        " --set map.path=" + (dir / "map" / "map_metadata.txt").string() +
                        " --set fixes.path=" + (tmp / "fixes.csv").string(),
                    out);
  ASSERT_EQ(rc, 0) << out;
  expect_aero_vloc_never_false(CsvTable::read(tmp / "fixes.csv"), CsvTable::read(dir / "queries" / "queries.txt", ' '));
}

// `skyfix locate` with nothing but the three paths: no EXIF, so the scale is searched. Query 0
// is localized within 5 m: a single-match hypothesis finds its model at the 400 px level, and
// its guided matches' keypoint agreement is the evidence (docs/localization.md).
TEST(VgpsData, AeroVlocLocateDefaultsLocalizeQuery0Within5mAndRejectTheOutsideQuery) {
  SKYFIX_REQUIRE_DATA(dir, "aero-vloc");
  testing::TempDir tmp("vgps_aero_locate");
  std::string out;
  const int rc = sh(std::string(SKYFIX_BIN_DIR) + "/skyfix locate --map " + (dir / "map" / "map_metadata.txt").string() +
                        " --images " + (dir / "queries").string() + " --out " + (tmp / "fixes.csv").string(),
                    out);
  ASSERT_EQ(rc, 0) << out;
  const CsvTable f = CsvTable::read(tmp / "fixes.csv");
  expect_aero_vloc_never_false(f, CsvTable::read(dir / "queries" / "queries.txt", ' '));
  EXPECT_EQ(f.cell(0, f.column("status")), "ok") << f.cell(0, f.column("reason"));
}

// brighton-beach: 18 DJI photos at 40 m against ODM's 0.3 m orthophoto of them, with nothing
// but the three paths: frames come to the map's scale from EXIF focal length and XMP height.
// The first flight line (DJI_0018-0023) lies mostly off the orthophoto (13-27 % of each
// footprint on it); the twelve frames of the other two lines and three of the first are
// localized, and none wrongly. (Before scale-aware matching: 1 of 18; before the a contrario
// test counted only the matches on the map's data, the homography refinement was kept inside
// its inliers and min_inliers was 8: 12.)
TEST(VgpsData, BrightonBeachLocateDefaultsLocalizeTheTwoLinesOverTheMap) {
  SKYFIX_REQUIRE_DATA(dir, "brighton-beach");
  testing::TempDir tmp("vgps_brighton_locate");
  std::string out;
  const int rc = sh(std::string(SKYFIX_BIN_DIR) + "/skyfix locate --map " +
                        (dir / "odm_testerarm" / "odm_orthophoto.tif").string() + " --images " +
                        (dir / "images").string() + " --out " + (tmp / "fixes.csv").string(),
                    out);
  ASSERT_EQ(rc, 0) << out;
  const CsvTable f = CsvTable::read(tmp / "fixes.csv");
  const CsvTable exif = CsvTable::read(dir / "exif_xmp.csv");
  ASSERT_EQ(f.rows(), 18u);
  std::map<std::string, geo::LatLon> truth;
  for (std::size_t r = 0; r < exif.rows(); ++r)
    truth[exif.cell(r, exif.require_column("FileName"))] = {*exif.number(r, exif.require_column("GPSLatitude")),
                                                            *exif.number(r, exif.require_column("GPSLongitude"))};
  int within = 0, wrong = 0;
  std::vector<double> errors;
  for (std::size_t r = 0; r < f.rows(); ++r) {
    if (f.cell(r, f.column("status")) != "ok") continue;
    const geo::LatLon t = truth.at(f.cell(r, f.column("image")));
    const geo::UtmCoord a = geo::to_utm(t), b = geo::to_utm({std::stod(f.cell(r, f.column("lat"))),
                                                              std::stod(f.cell(r, f.column("lon")))}, a.zone);
    const double err = std::hypot(a.easting_m - b.easting_m, a.northing_m - b.northing_m);
    errors.push_back(err);
    (err < 5 ? within : wrong)++;
  }
  std::sort(errors.begin(), errors.end());
  std::printf("brighton-beach: %d of 18 within 5 m of EXIF GPS, %d farther; median %.2f m\n", within, wrong,
              errors.empty() ? NAN : errors[errors.size() / 2]);
  // Issue 11: at least 80 % within 5 m (15 of 18) with no option.
  EXPECT_GE(within, 15) << "12 with every match counted, the refinement beyond its inliers and min_inliers 8";
  EXPECT_EQ(wrong, 0);
}

}  // namespace

// The shipped config on real imagery: 2016 map, 2018 queries (the naip-nd protocol).
TEST(BenchData, MatchersConfigOnNaipBeatsTheNaiveApproach) {
  SKYFIX_REQUIRE_DATA(naip, "naip-nd");
  testing::TempDir dir("bench_naip");
  const std::string cmd =
      std::string(SKYFIX_BIN_DIR) + "/skyfix bench " + SKYFIX_SOURCE_DIR + "/configs/bench/matchers.toml -q --no-plots -o " +
      dir.path().string() +
      " --set 'matrix.datasets=[\"naip-nd\"]' --set 'matrix.features=[\"sift\"]' --set rotation.enabled=false"
      " --set 'matrix.filters=[\"ransac\"]' --set 'matrix.matchers=[\"bf\", \"naive\"]'"
      " --set queries.count=20 --set naip-nd.map=" +
      (naip / "m_4709963_se_14_1_20160816.tif").string() +
      " --set naip-nd.queries_from=" + (naip / "m_4709963_se_14_1_20180716.tif").string();
  const auto r = testing::run_shell(cmd);
  ASSERT_EQ(r.code, 0) << r.output;
  const CsvTable t = CsvTable::read(dir.path() / "results.csv");
  ASSERT_EQ(t.rows(), 2u);  // sift + bf + ransac, sift + naive
  auto row = [&](const std::string& matcher) -> std::size_t {
    for (std::size_t i = 0; i < t.rows(); ++i)
      if (t.cell(i, t.require_column("matcher")) == matcher) return i;
    ADD_FAILURE() << "no " << matcher << " row";
    return 0;
  };
  const std::size_t tm = row("bf"), naive = row("naive");
  auto num = [&](std::size_t r, const char* col) { return t.number(r, t.require_column(col)).value_or(NAN); };
  EXPECT_EQ(t.cell(tm, t.require_column("dataset")), "naip-nd");
  EXPECT_EQ(num(tm, "frames"), 20);
  EXPECT_EQ(num(tm, "false_fixes"), 0);
  EXPECT_GT(num(tm, "rate"), num(naive, "rate"));
  EXPECT_GE(num(tm, "rate"), 0.5);
  EXPECT_LT(num(tm, "median_m"), 5.0);  // one map pixel
}

// The shipped bench config's photo data sets: real photos and their truth, through the
// localization pipeline, scored as the locate tests above score them.
TEST(BenchData, PhotoDataSetsOfTheShippedConfigGiveNoFalseFix) {
  SKYFIX_REQUIRE_DATA(brighton, "brighton-beach");
  SKYFIX_REQUIRE_DATA(aero, "aero-vloc");
  testing::TempDir dir("bench_photos_real");
  const std::string cmd = std::string(SKYFIX_BIN_DIR) + "/skyfix bench " + SKYFIX_SOURCE_DIR +
                          "/configs/bench/matchers.toml -q --no-plots -o " + dir.path().string() +
                          " --set 'matrix.datasets=[\"brighton-beach\", \"aero-vloc\"]' --set 'matrix.features=[\"sift\"]'"
                          " --set 'matrix.filters=[\"ransac\"]' --set 'matrix.matchers=[\"bf\"]'"
                          " --set brighton-beach.map=" + (brighton / "odm_testerarm" / "odm_orthophoto.tif").string() +
                          " --set brighton-beach.images=" + (brighton / "images").string() +
                          " --set brighton-beach.truth=" + (brighton / "exif_xmp.csv").string() +
                          " --set aero-vloc.map=" + (aero / "map" / "map_metadata.txt").string() +
                          " --set aero-vloc.images=" + (aero / "queries").string() +
                          " --set aero-vloc.truth=" + (aero / "queries" / "queries.txt").string();
  const auto r = testing::run_shell(cmd);
  ASSERT_EQ(r.code, 0) << r.output;
  const CsvTable t = CsvTable::read(dir.path() / "results.csv");
  ASSERT_EQ(t.rows(), 2u);
  for (std::size_t i = 0; i < t.rows(); ++i) {
    const std::string ds = t.cell(i, t.require_column("dataset"));
    const double localized = *t.number(i, t.require_column("localized")), frames = *t.number(i, t.require_column("frames"));
    std::printf("bench %s: sift + bf + ransac: %g of %g within 5 m\n", ds.c_str(), localized, frames);
    EXPECT_EQ(*t.number(i, t.require_column("false_fixes")), 0) << ds;
    if (ds == "brighton-beach") {
      EXPECT_EQ(frames, 18);
      EXPECT_GE(localized, 12) << "as skyfix locate: the two lines over the orthophoto";
    } else {
      EXPECT_EQ(ds, "aero-vloc");
      EXPECT_EQ(frames, 2);
    }
  }
}

}  // namespace skyfix
