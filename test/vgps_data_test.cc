// The shipped visual GPS configs on real data, run as users run them.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>

#include "skyfix/core/geo/geodesy.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/test/kit/data.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

int sh(const std::string& cmd, std::string& output) {
  const testing::ShellResult r = testing::run_shell(cmd);
  output += r.output;
  return r.code;
}

// Query 0 is a real UAV photo of another season over the map; query 1 lies elsewhere. Ground
// truth: queries/queries.txt (lon lat).
TEST(VgpsData, AeroVlocQueryZeroWithinFiveMetresAndTheOutsideQueryRejected) {
  SKYFIX_REQUIRE_DATA(dir, "aero-vloc");
  testing::TempDir tmp("vgps_aero");
  std::string out;
  const int rc = sh(std::string(SKYFIX_BIN_DIR) + "/skyfix run " + SKYFIX_SOURCE_DIR +
                        "/configs/data/aero-vloc-vgps.toml --set camera.path=" + (dir / "queries").string() +
                        " --set map.path=" + (dir / "map" / "map_metadata.txt").string() +
                        " --set fixes.path=" + (tmp / "fixes.csv").string(),
                    out);
  ASSERT_EQ(rc, 0) << out;
  const CsvTable f = CsvTable::read(tmp / "fixes.csv");
  const CsvTable truth = CsvTable::read(dir / "queries" / "queries.txt", ' ');
  ASSERT_EQ(f.rows(), 2u);
  EXPECT_EQ(f.cell(0, f.column("image")), "0.jpg");
  ASSERT_EQ(f.cell(0, f.column("status")), "ok") << f.cell(0, f.column("reason"));
  const geo::LatLon t{std::stod(truth.cell(0, truth.column("lat"))), std::stod(truth.cell(0, truth.column("lon")))};
  const geo::UtmCoord a = geo::to_utm(t), b = geo::to_utm({std::stod(f.cell(0, f.column("lat"))),
                                                            std::stod(f.cell(0, f.column("lon")))}, a.zone);
  const double err = std::hypot(a.easting_m - b.easting_m, a.northing_m - b.northing_m);
  std::printf("aero-vloc query 0: %.2f m from its ground truth, %s inliers\n", err, f.cell(0, f.column("inliers")).c_str());
  EXPECT_LT(err, 5.0);
  EXPECT_NE(f.cell(1, f.column("status")), "ok") << "query 1 is outside the map";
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

}  // namespace skyfix
