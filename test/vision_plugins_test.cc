// The vision plugins, each through its family's contract suite: one line per plugin.
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "skyfix/core/msg/vision.h"
#include "skyfix/estimators/features/feature_stage.h"
#include "skyfix/test/kit/contracts.h"
#include "skyfix/test/kit/node_runner.h"

namespace skyfix {

TEST(VisionPlugins, FeatureExtractors) {
  testing::ExpectFeatureExtractorContract("type = \"sift\"\nn_features = 800");
  testing::ExpectFeatureExtractorContract("type = \"sift\"\nn_features = 800\nrootsift = true");
  testing::ExpectFeatureExtractorContract("type = \"orb\"\nn_features = 800");
  testing::ExpectFeatureExtractorContract("type = \"akaze\"\nn_features = 800");
}

// A feature stage: a feature node type run outside a graph (db build, raster maps, the bench).
TEST(VisionPlugins, FeatureStageRunsAFeatureNodeTypeOutsideAGraphAndHonoursTheMask) {
  testing::ensure_plugins_loaded();
  const FeatureStage sift(NodeRegistry::global(), StageSpec::parse("sift n_features=300 rootsift=true"));
  EXPECT_EQ(sift.descriptor_params(), "rootsift=true");  // the rest only changes which features are found
  EXPECT_NE(sift.params().find("n_features=300"), std::string::npos) << sift.params();
  EXPECT_NE(sift.params().find("grid_cols=4"), std::string::npos) << sift.params();  // defaults filled
  EXPECT_EQ(sift.with("n_features", std::int64_t{100}).spec().str(), "sift n_features=100 rootsift=true");
  cv::Mat img(240, 320, CV_8UC3);
  cv::randu(img, 0, 255);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.5);
  cv::Mat mask = cv::Mat::zeros(img.size(), CV_8U);
  mask(cv::Rect(160, 0, 160, 240)).setTo(255);
  const ImageFeaturesFn ex = sift.make_extractor();
  const msg::Features all = ex(img, cv::Mat()), right = ex(img, mask);
  EXPECT_EQ(all.extractor, "sift-root");
  EXPECT_GT(all.keypoints.size(), 200u);
  EXPECT_GT(right.keypoints.size(), 100u);
  EXPECT_EQ(right.descriptors.rows, static_cast<int>(right.keypoints.size()));
  for (const auto& k : right.keypoints) EXPECT_GE(k.pt.x, 159.0f);
  // A node that ignores the mask has its keypoints on mask = 0 removed afterwards.
  msg::Features f = all;
  drop_masked(f, mask);
  EXPECT_LT(f.keypoints.size(), all.keypoints.size());
  EXPECT_EQ(f.descriptors.rows, static_cast<int>(f.keypoints.size()));
  for (const auto& k : f.keypoints) EXPECT_GE(k.pt.x, 159.0f);
  try {
    FeatureStage bad(NodeRegistry::global(), StageSpec::parse("ransac"), "test stage");
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_NE(e.diagnostics().str().find("node type 'ransac' does not fit a feature stage: it takes matches (Matches)"),
              std::string::npos)
        << e.diagnostics().str();
  }
}

TEST(VisionPlugins, OutlierFilters) {
  for (const char* m : {"ransac", "rho", "usac_default", "usac_magsac", "usac_accurate"})
    testing::ExpectOutlierFilterContract(std::string("type = \"ransac\"\nmethod = \"") + m + "\"");
  // Least median of squares breaks down at 50% outliers, by construction.
  testing::ExpectOutlierFilterContract("type = \"ransac\"\nmethod = \"lmeds\"", 0.4);
  for (const char* model : {"affine", "similarity"})
    for (const char* m : {"ransac", "usac_magsac"})
      testing::ExpectOutlierFilterContract(std::string("type = \"ransac\"\nmodel = \"") + model + "\"\nmethod = \"" + m +
                                           "\"");
  testing::ExpectOutlierFilterContract("type = \"fgm\"");                    // instead of RANSAC (LMedS fit)
  testing::ExpectOutlierFilterContract("type = \"fgm\"\nfit = \"ransac\"");  // before RANSAC
}

TEST(VisionPlugins, MatcherEmitsNothingBeforeATrainArrivesThenMatches) {
  testing::NodeRunner ex("type = \"sift\"\nn_features = 300");
  msg::Image img;
  img.pixels = cv::Mat(240, 320, CV_8UC3);
  cv::randu(img.pixels, 0, 255);
  cv::GaussianBlur(img.pixels, img.pixels, cv::Size(5, 5), 1.5);
  ex.feed("image", 10, img);
  ex.run();
  const Packet f = ex.outputs("features")[0];
  testing::NodeRunner m("type = \"matcher\"\nratio = 0.9");
  m.feed("query", f.at(5));   // before any train: nothing
  m.feed("train", f.at(7));
  m.feed("query", f.at(20));  // the same features: every match is itself
  m.run();
  ASSERT_EQ(m.outputs("matches").size(), 1u);
  const auto& mm = m.outputs("matches")[0].get<msg::Matches>();
  EXPECT_GT(mm.matches.size(), 100u);
  for (const auto& d : mm.matches) EXPECT_EQ(d.queryIdx, d.trainIdx);
}

}  // namespace skyfix

#include "skyfix/core/msg/estimates.h"
#include "skyfix/sensors/sim/query_frames.h"
#include "skyfix/sensors/sim/world.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {

// tile_matcher in isolation: a raster map tiled in memory on the first frame, one fix per
// frame at its timestamp, named after the frame, and a match picture per frame.
TEST(VisionPlugins, TileMatcherLocalizesFramesOnARasterMap) {
  testing::TempDir dir("tile_matcher");
  sim::WorldOptions wo;
  wo.size_px = 768;
  const GeoRaster world = sim::generate_world(wo);
  world.save_geotiff(dir / "world.tif");
  sim::QueryOptions qo;
  qo.count = 4;
  qo.size_px = 256;
  const auto queries = sim::make_queries(world, qo);
  testing::NodeRunner ex("type = \"sift\"\nn_features = 1000");
  for (std::size_t i = 0; i < queries.size(); ++i) {
    msg::Image img;
    img.pixels = queries[i].image;
    img.source = "q" + std::to_string(i) + ".png";
    ex.feed("image", Timestamp(i + 1) * 100, img);
  }
  ex.run();
  testing::NodeRunner m("type = \"tile_matcher\"\npath = \"world.tif\"\ntile_px = 384\nmap_features = 1500\n"
                        "draw_dir = \"pics\"",
                        dir.path().string());
  for (const Packet& p : ex.outputs("features")) m.feed("features", p);
  m.connect_empty("prior").connect_empty("attitude");
  m.run();
  const auto& fixes = m.outputs("fix");
  ASSERT_EQ(fixes.size(), queries.size());
  for (std::size_t i = 0; i < fixes.size(); ++i) {
    const auto& f = fixes[i].get<msg::PoseEstimate>();
    EXPECT_EQ(fixes[i].timestamp(), Timestamp(i + 1) * 100);
    ASSERT_EQ(f.status, msg::FixStatus::kOk) << f.reason;
    EXPECT_EQ(f.image, "q" + std::to_string(i) + ".png");
    EXPECT_NEAR(f.east_m, queries[i].truth_utm.easting_m, 1.0);
    EXPECT_NEAR(f.north_m, queries[i].truth_utm.northing_m, 1.0);
    EXPECT_TRUE(std::filesystem::exists(dir / "pics" / ("q" + std::to_string(i) + "_match.jpg")));
  }
}

}  // namespace skyfix
