// The vision plugins, each through its family's contract suite: one line per plugin.
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "skyfix/core/msg/vision.h"
#include "skyfix/test/kit/contracts.h"
#include "skyfix/test/kit/node_runner.h"

namespace skyfix {

TEST(VisionPlugins, FeatureExtractors) {
  testing::ExpectFeatureExtractorContract("type = \"sift\"\nn_features = 800");
  testing::ExpectFeatureExtractorContract("type = \"sift\"\nn_features = 800\nrootsift = true");
  testing::ExpectFeatureExtractorContract("type = \"orb\"\nn_features = 800");
  testing::ExpectFeatureExtractorContract("type = \"akaze\"\nn_features = 800");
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
