// The bench's cells and rotation study on a small generated world, where the truth is exact.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "skyfix/estimators/evaluation/map_benchmark.h"
#include "skyfix/test/kit/temp_dir.h"
#include "skyfix/test/kit/worlds.h"

namespace skyfix {
namespace {

const GeoRaster& world() { return testing::small_world(); }  // 512 m x 512 m at 0.5 m

sim::QueryOptions few_queries(int n) {
  sim::QueryOptions q;
  q.count = n;
  return q;
}

BenchMapOptions small_map() {
  BenchMapOptions m;
  m.tile_px = 256;
  m.map_features = 500;
  m.query_features = 500;
  return m;
}

TEST(MapBenchmark, SiftCellsLocalizeSameWorldFramesAndCountTheirInliers) {
  const BenchDataset d = make_bench_dataset("small", {{"world", world()}}, world(), few_queries(8));
  ASSERT_EQ(d.truth_en.size(), 8u);
  const FeatureSet f = prepare_features(d, builtin_features("sift"), small_map(), /*naive=*/true);
  ASSERT_EQ(f.queries.size(), 8u);
  EXPECT_GT(f.db->tiles.size(), 4u);
  EXPECT_GT(f.naive_db->tiles.size(), f.db->tiles.size() - 1);  // 256 px at 50%: as many or more
  for (const char* filter : {"ransac", "fgm"}) {
    const CellResult c = run_cell(d, f, "bf", filter, TileMatcherOptions{}, 25);
    SCOPED_TRACE(filter);
    EXPECT_EQ(c.score.frames, 8);
    EXPECT_EQ(c.score.localized, 8);
    EXPECT_EQ(c.score.false_fixes, 0);
    EXPECT_LT(c.score.median_error_m, 0.5);
    EXPECT_EQ(c.modelled, 8);
    EXPECT_GT(c.inlier_ratio, 0.3);
    EXPECT_LE(c.inlier_ratio, 1.0);
    EXPECT_EQ(c.fixes.size(), 8u);
    EXPECT_EQ(cell_label(c), std::string("sift + bf + ") + filter);
  }
  const CellResult naive = run_cell(d, f, "naive", "ransac", TileMatcherOptions{}, 25);
  EXPECT_EQ(naive.score.frames, 8);
  EXPECT_EQ(cell_label(naive), "sift + naive");
  EXPECT_THROW(run_cell(d, f, "naive", "fgm", TileMatcherOptions{}, 25), Error);
  EXPECT_THROW(run_cell(d, f, "kdtree", "ransac", TileMatcherOptions{}, 25), Error);
  EXPECT_THROW(builtin_features("surf"), Error);
}

TEST(MapBenchmark, RotationStudyCountsCorrectMatchesAtEveryAngle) {
  RotationOptions o;
  o.count = 6;
  o.angles_deg = {0, 90, 135};
  o.n_features = 600;
  const auto rows = rotation_study("small", world(), world(), few_queries(1), builtin_features("sift"), o);
  ASSERT_EQ(rows.size(), 3u);
  for (const auto& r : rows) {
    SCOPED_TRACE(r.angle_deg);
    EXPECT_EQ(r.frames, 6);
    EXPECT_GT(r.tentative, 6 * 30);
    // SIFT is rotation invariant: most tentative matches are right at every angle.
    EXPECT_GT(r.matching_rate(), 0.8);
    EXPECT_EQ(r.frames_matched, 6);
  }
  EXPECT_EQ(rows[1].angle_deg, 90);
}

TEST(MapBenchmark, RotationTruthGoesThroughGeoreferenceWhenRastersDiffer) {
  // Queries from a crop of the world (another geotransform): the truth must still map them
  // onto the database frames cut from the world itself.
  const GeoRaster crop = world().crop(cv::Rect(37, 53, 900, 900));
  RotationOptions o;
  o.count = 5;
  o.angles_deg = {45};
  o.n_features = 600;
  const auto rows = rotation_study("crop", world(), crop, few_queries(1), builtin_features("sift"), o);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_GT(rows[0].matching_rate(), 0.8);
  EXPECT_EQ(rows[0].frames_matched, 5);
}

TEST(MapBenchmark, WritersGiveOneRowPerCellAndOneTablePerDataset) {
  CellResult a, b;
  a.dataset = "one", a.features = "sift", a.matcher = "bf", a.filter = "ransac";
  a.score.frames = 10, a.score.localized = 9, a.score.median_error_m = 1.5, a.score.p90_error_m = 2;
  b = a;
  b.dataset = "two", b.matcher = "naive", b.score.median_error_m = NAN;
  RotationResult r;
  r.dataset = "one", r.features = "orb", r.angle_deg = 45, r.frames = 3, r.tentative = 100, r.correct = 40;
  testing::TempDir dir("map_benchmark_writers");
  write_cells_csv({a, b}, dir.path() / "r.csv");
  write_rotation_csv({r}, dir.path() / "rot.csv");
  std::ifstream in(dir.path() / "r.csv");
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) ++lines;
  EXPECT_EQ(lines, 3);
  const std::string md = cells_markdown({a, b}, {"rate", "error"});
  EXPECT_NE(md.find("**one**"), std::string::npos);
  EXPECT_NE(md.find("**two**"), std::string::npos);
  EXPECT_NE(md.find("| sift + bf + ransac | 9/10 | 90.0% | 1.50 m | 2.00 m |"), std::string::npos) << md;
  EXPECT_NE(md.find("| sift + naive | 9/10 | 90.0% | - |"), std::string::npos) << md;
  EXPECT_EQ(md.find("ms/frame"), std::string::npos);  // not asked for
  EXPECT_NE(rotation_markdown({r}).find("| 45° | 40.0% (0/3) |"), std::string::npos) << rotation_markdown({r});
  const std::string j = bench_json({a, b}, {r});
  EXPECT_NE(j.find("\"median_m\": null"), std::string::npos);
  EXPECT_NE(j.find("\"matching_rate\": 0.4"), std::string::npos);
}

}  // namespace
}  // namespace skyfix
