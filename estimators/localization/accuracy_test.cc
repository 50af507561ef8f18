// Map localization accuracy against ground truth (issue #4's acceptance): the synthetic
// world, cross-year NAIP against the naive approach, and the aero-vloc queries.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <filesystem>
#include <string>

#include "skyfix/estimators/localization/evaluation.h"
#include "skyfix/estimators/localization/naive_baseline.h"
#include "skyfix/estimators/localization/tile_matcher.h"
#include "skyfix/sensors/sim/query_frames.h"
#include "skyfix/sensors/sim/world.h"
#include "skyfix/test/kit/data.h"

namespace skyfix {
namespace {

struct Scores {
  LocalizationScore ours, naive;
};

// Map from `map`, queries rendered from `source` by the naip-nd protocol; the tile matcher
// with its defaults (global search: no prior) and, when asked, the naive approach.
Scores localize_queries(const GeoRaster& map, const GeoRaster& source, const sim::QueryOptions& qo, bool naive,
                        TileMatcherOptions o = {}) {
  MapBuildOptions b;  // the defaults: 512 px tiles, 50% overlap, SIFT 2000 per tile
  auto db = std::make_shared<const MapDatabase>(build_map({{"map", map}}, b));
  o.mode = "global";
  TileMatcher m(db, o);
  FeatureOptions qf;
  qf.n_features = 1000;
  const FeatureExtractor ex(qf);
  const auto queries = sim::make_queries(source, qo);
  std::vector<std::pair<double, double>> truth;
  std::vector<msg::PoseEstimate> ours, base;
  MapDatabase naive_db;
  if (naive) {
    b.tile_px = 256;  // the protocol's naive tiling
    naive_db = build_map({{"map", map}}, b);
  }
  for (const auto& q : queries) {
    const auto u = geo::to_utm(q.truth, db->utm_zone);
    truth.emplace_back(u.easting_m, u.northing_m);
    msg::Features f = ex.extract(q.image);
    f.image.pixels = q.image;  // the frame, as a camera node attaches it (the dense check reads it)
    ours.push_back(m.localize_global(f).pose);
    if (naive) base.push_back(naive_localize(f, naive_db).pose);
  }
  Scores r;
  r.ours = score_fixes(ours, truth);
  if (naive) r.naive = score_fixes(base, truth);
  return r;
}

// One year of naip-nd.
GeoRaster naip_year(const std::filesystem::path& dir, const std::string& year) {
  return GeoRaster::load(dir / ("m_4709963_se_14_1_" + year + ".tif"));
}

TEST(Accuracy, SyntheticWorldHundredFramesAnyHeadingAndScale) {
  const GeoRaster world = sim::generate_world(sim::WorldOptions{});  // the default world of make demo
  sim::QueryOptions qo;
  qo.count = 100;
  qo.scale_min = 0.7, qo.scale_max = 1.4;
  qo.seed = 11;
  const Scores r = localize_queries(world, world, qo, false);
  std::printf("synthetic world: %s\n", to_string(r.ours).c_str());
  EXPECT_GE(r.ours.rate(), 0.98);
  EXPECT_EQ(r.ours.false_fixes, 0);
  EXPECT_LE(r.ours.median_error_m / world.gsd_m(), 0.5) << "median error in map pixels";
}

TEST(Accuracy, NaipAcrossYearsBeatsTheNaiveApproachWithoutFalseFixes) {
  SKYFIX_REQUIRE_DATA(dir, "naip-nd");
  sim::QueryOptions qo;
  qo.count = 40;
  qo.seed = 5;
  for (const auto& [map_year, query_year] : {std::pair{"20160816", "20180716"}, std::pair{"20180716", "20160816"}}) {
    const GeoRaster map = naip_year(dir, map_year), src = naip_year(dir, query_year);
    const Scores r = localize_queries(map, src, qo, true);
    std::printf("naip map %s queries %s: tile_matcher %s | naive %s\n", map_year, query_year, to_string(r.ours).c_str(),
                to_string(r.naive).c_str());
    EXPECT_EQ(r.ours.false_fixes, 0);
    EXPECT_GE(r.ours.rate(), 0.6);
    EXPECT_GE(r.ours.rate(), r.naive.rate() + 0.25) << "a wide margin over the naive approach";
  }
}

// The dense check on the year pairs where the matches alone leave most frames in doubt: it
// keeps many more, and no false one (2009's and 2014's wetlands look alike a few tens of metres
// apart; docs/localization.md).
TEST(Accuracy, NaipDenseCheckKeepsFramesTheMatchesLeaveInDoubtWithoutFalseFixes) {
  SKYFIX_REQUIRE_DATA(dir, "naip-nd");
  sim::QueryOptions qo;
  qo.count = 40;
  qo.seed = 5;
  for (const auto& [map_year, query_year] : {std::pair{"20160816", "20140720"}, std::pair{"20140720", "20090818"}}) {
    const GeoRaster map = naip_year(dir, map_year), src = naip_year(dir, query_year);
    TileMatcherOptions off;
    off.dense_check = false;
    const Scores with = localize_queries(map, src, qo, false), without = localize_queries(map, src, qo, false, off);
    std::printf("naip map %s queries %s: dense check %s | without %s\n", map_year, query_year,
                to_string(with.ours).c_str(), to_string(without.ours).c_str());
    EXPECT_EQ(with.ours.false_fixes, 0);
    EXPECT_GE(with.ours.localized, without.ours.localized);
    if (std::string(query_year) == "20140720") {
      EXPECT_GE(with.ours.rate(), without.ours.rate() + 0.15);
    }
  }
}

// Query 1 of aero-vloc lies outside the map: whatever the matcher finds there must not be
// reported as a fix.
TEST(Accuracy, AeroVlocQueryOutsideTheMapIsNotAFix) {
  SKYFIX_REQUIRE_DATA(dir, "aero-vloc");
  MapBuildOptions b;
  auto db = std::make_shared<const MapDatabase>(build_map(load_map_rasters(dir / "map" / "map_metadata.txt"), b));
  TileMatcherOptions o;
  o.mode = "global";
  TileMatcher m(db, o);
  cv::Mat q = cv::imread((dir / "queries" / "1.png").string());
  ASSERT_FALSE(q.empty());
  FeatureOptions qf;
  qf.n_features = 3000;
  const LocalizeResult r = m.localize_global(FeatureExtractor(qf).extract(q));
  EXPECT_NE(r.pose.status, msg::FixStatus::kOk) << r.pose.lat_deg << ", " << r.pose.lon_deg;
}

}  // namespace
}  // namespace skyfix
