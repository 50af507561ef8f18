// Foxglove views and the messages' own JSON (core/msg/foxglove.h), and the JSON writer under them.
#include "skyfix/core/msg/foxglove.h"

#include <gtest/gtest.h>

#include "skyfix/core/base/json_writer.h"
#include "skyfix/core/msg/basic.h"
#include "skyfix/core/msg/estimates.h"
#include "skyfix/core/msg/health.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/core/msg/vision.h"

namespace skyfix {

struct Opaque {
  int n = 0;
};
template <>
struct MessageTraits<Opaque> {
  static constexpr const char* kName = "TestOpaque";
  static constexpr const char* kDoc = "a message with no tabular form";
};

namespace {

TEST(JsonWriter, PlacesCommasAndWritesNonFiniteNumbersAsNull) {
  JsonWriter j;
  j.begin_object().field("a", 1.5).field("b", NAN).key("c").begin_array().value(1).value("x\"y").begin_object().end_object();
  j.end_array().field("d", true).key("e").null().end_object();
  EXPECT_EQ(j.str(), R"({"a":1.5,"b":null,"c":[1,"x\"y",{}],"d":true,"e":null})");
}

TEST(JsonWriter, Base64MatchesTheRfc4648TestVectors) {
  const std::pair<const char*, const char*> vectors[] = {{"", ""},         {"f", "Zg=="},         {"fo", "Zm8="},
                                                         {"foo", "Zm9v"},  {"foob", "Zm9vYg=="},  {"fooba", "Zm9vYmE="},
                                                         {"foobar", "Zm9vYmFy"}};
  for (const auto& [in, out] : vectors) EXPECT_EQ(base64_encode(in), out) << in;
}

TEST(FoxgloveViews, AnOkPoseIsALocationFixAndAPoseInItsUtmFrame) {
  msg::PoseEstimate p;
  p.status = msg::FixStatus::kOk;
  p.source = "tile_matcher";
  p.lat_deg = 47.1, p.lon_deg = 9.2, p.alt_m = 500;
  p.east_m = 500000, p.north_m = 5200000, p.utm_zone = 32;
  p.heading_deg = 90;  // east: yaw 0 in ENU
  p.covariance_enu = Eigen::Vector3d(4, 9, 16).asDiagonal();
  FoxgloveViews v;
  message_type<msg::PoseEstimate>()->foxglove(&p, 1500000000, v);
  ASSERT_EQ(v.views().size(), 2u);
  EXPECT_EQ(v.views()[0].suffix, "fix");
  EXPECT_EQ(v.views()[0].schema, "foxglove.LocationFix");
  EXPECT_EQ(v.views()[0].json,
            R"({"timestamp":{"sec":1,"nsec":500000000},"frame_id":"tile_matcher","latitude":47.1,"longitude":9.2,)"
            R"("altitude":500,"position_covariance":[4,0,0,0,9,0,0,0,16],"position_covariance_type":3})");
  EXPECT_EQ(v.views()[1].schema, "foxglove.PoseInFrame");
  EXPECT_NE(v.views()[1].json.find(R"("frame_id":"utm32n")"), std::string::npos) << v.views()[1].json;
  EXPECT_NE(v.views()[1].json.find(R"("orientation":{"x":0,"y":0,"z":0,"w":1})"), std::string::npos)
      << "heading 90 (east) is no turn in ENU: " << v.views()[1].json;

  p.status = msg::FixStatus::kRejected;
  v.clear();
  message_type<msg::PoseEstimate>()->foxglove(&p, 1, v);
  EXPECT_TRUE(v.views().empty()) << "a rejected fix is not drawn on the map";
}

TEST(FoxgloveViews, OrientationFollowsHeadingPitchAndRoll) {
  const Eigen::Vector3d forward = enu_orientation(0, 0, 0) * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((forward - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12) << "heading 0: the nose points north";
  const Eigen::Vector3d nose = enu_orientation(90, 10, 0) * Eigen::Vector3d::UnitX();
  EXPECT_GT(nose.z(), 0.17) << "pitch up raises the nose";
  const Eigen::Vector3d left = enu_orientation(90, 0, 10) * Eigen::Vector3d::UnitY();
  EXPECT_GT(left.z(), 0.17) << "roll right raises the left wing";
}

TEST(FoxgloveViews, EveryWellKnownSchemaTheViewsUseIsKnown) {
  for (const char* s : {"foxglove.LocationFix", "foxglove.PoseInFrame", "foxglove.CompressedImage", "foxglove.ImageAnnotations"}) {
    const std::string_view text = foxglove_schema(s);
    ASSERT_FALSE(text.empty()) << s;
    EXPECT_NE(text.find(std::string("\"title\":\"") + s + "\""), std::string::npos) << text;
  }
  EXPECT_TRUE(foxglove_schema("foxglove.Nothing").empty());
}

TEST(FoxgloveViews, MatchesAreAnnotationsOverTheirFrameInliersApart) {
  msg::Matches m;
  m.query.keypoints = {cv::KeyPoint(10, 20, 3), cv::KeyPoint(30, 40, 3)};
  m.matches = {cv::DMatch(0, 0, 1.f), cv::DMatch(1, 1, 1.f)};
  m.inlier_mask = {1, 0};
  FoxgloveViews v;
  message_type<msg::Matches>()->foxglove(&m, 0, v);
  ASSERT_EQ(v.views().size(), 1u);
  EXPECT_EQ(v.views()[0].schema, "foxglove.ImageAnnotations");
  const std::string& j = v.views()[0].json;
  EXPECT_NE(j.find(R"("points":[{"x":30,"y":40}])"), std::string::npos) << "the outlier, in its own set: " << j;
  EXPECT_NE(j.find(R"("points":[{"x":10,"y":20}])"), std::string::npos) << "the inlier: " << j;
  EXPECT_NE(j.find("1 of 2 matches kept"), std::string::npos) << j;
}

TEST(MessageJson, ColumnsAreFieldsNumbersStayNumbersEmptyCellsAreNull) {
  msg::PoseEstimate p;
  p.status = msg::FixStatus::kRejected;
  p.reason = "too few inliers";
  p.inliers = 7;
  const MessageType& t = *message_type<msg::PoseEstimate>();
  const std::string j = message_json(t, &p);
  EXPECT_NE(j.find(R"("status":"rejected")"), std::string::npos) << j;
  EXPECT_NE(j.find(R"("inliers":7)"), std::string::npos) << j;
  EXPECT_NE(j.find(R"("lat":null)"), std::string::npos) << j;
  EXPECT_NE(j.find(R"("reason":"too few inliers")"), std::string::npos) << j;
  // The schema types the columns as the traits declare, whatever the first message holds.
  const std::string s = message_json_schema(t, &p);
  EXPECT_NE(s.find(R"("title":"skyfix.PoseEstimate")"), std::string::npos) << s;
  EXPECT_NE(s.find(R"("lat":{"type":"number"})"), std::string::npos) << s;
  EXPECT_NE(s.find(R"("ground_source":{"type":"string"})"), std::string::npos) << s;
  EXPECT_NE(s.find(R"("reason":{"type":"string"})"), std::string::npos) << s;
}

TEST(MessageJson, EveryCellIsValidJsonWhateverItHolds) {
  msg::Vector v;
  v.values = {INFINITY, -INFINITY, 1e300, -0.5, 3};
  const std::string j = message_json(*message_type<msg::Vector>(), &v);
  EXPECT_EQ(j, R"({"v0":"inf","v1":"-inf","v2":1e+300,"v3":-0.5,"v4":3})");
}

TEST(MessageJson, AMultiRowTypeIsAListOfRows) {
  msg::Health h;
  h.nodes.resize(2);
  h.nodes[0].node = "a";
  h.nodes[1].node = "b";
  const std::string j = message_json(*message_type<msg::Health>(), &h);
  ASSERT_EQ(j.rfind(R"({"rows":[{)", 0), 0u) << j;
  EXPECT_NE(j.find(R"("a")"), std::string::npos) << j;
  EXPECT_NE(j.find(R"("b")"), std::string::npos) << j;
}

TEST(MessageJson, ATypeWithNoTabularFormIsStillAMessage) {
  const Opaque o;
  const MessageType& t = *message_type<Opaque>();
  EXPECT_EQ(message_json(t, &o), R"({"message_type":"TestOpaque"})");
  EXPECT_NE(message_json_schema(t, &o).find(R"("title":"skyfix.TestOpaque")"), std::string::npos);
}

}  // namespace
}  // namespace skyfix
