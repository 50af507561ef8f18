// Packets as Foxglove topics (sensors/io/foxglove_topics.h).
#include "skyfix/sensors/io/foxglove_topics.h"

#include <gtest/gtest.h>

#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/sensors.h"

namespace skyfix {
namespace {

msg::Image frame(int seed) {
  msg::Image m;
  m.pixels = cv::Mat(48, 64, CV_8UC1);
  cv::randu(m.pixels, seed, 255);
  m.camera_id = "down";
  return m;
}

TEST(FoxgloveTopics, APortIsItsOwnJsonAndItsViewsOnTopicsBesideIt) {
  FoxgloveTopics topics({});
  std::vector<FoxgloveTopics::Message> out;
  msg::GnssFix f;
  f.lat_deg = 47, f.lon_deg = 9, f.h_std_m = 2, f.v_std_m = 3;
  topics.encode("/data/gnss", Packet::make(5, f), out);
  ASSERT_EQ(out.size(), 2u);
  const auto& c = topics.channels();
  EXPECT_EQ(c[static_cast<std::size_t>(out[0].channel)].topic, "/data/gnss");
  EXPECT_EQ(c[static_cast<std::size_t>(out[0].channel)].schema_name, "skyfix.GnssFix");
  EXPECT_EQ(c[static_cast<std::size_t>(out[1].channel)].topic, "/data/gnss/fix");
  EXPECT_EQ(c[static_cast<std::size_t>(out[1].channel)].schema_name, "foxglove.LocationFix");
  EXPECT_NE(out[1].json.find(R"("position_covariance":[2,0,0,0,2,0,0,0,9],"position_covariance_type":2)"),
            std::string::npos)
      << "the horizontal radius split over east and north: " << out[1].json;
  out.clear();
  topics.encode("/data/gnss", Packet::make(6, f), out);
  EXPECT_EQ(topics.channels().size(), 2u) << "channels are made once";
}

TEST(FoxgloveTopics, AFrameOnTwoPortsIsOneJpegAndAnotherFrameIsAnother) {
  FoxgloveTopics topics({});
  std::vector<FoxgloveTopics::Message> a, b, c;
  const msg::Image f1 = frame(0), f2 = frame(100);
  topics.encode("/data/image", Packet::make(1, f1), a);
  topics.encode("/vgps/out", Packet::make(1, f1), b);
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(a[1].json, b[1].json);
  EXPECT_NE(a[1].json.find(R"("format":"jpeg","data":"/9j/)"), std::string::npos) << a[1].json.substr(0, 120);
  topics.encode("/data/image", Packet::make(2, f2), c);
  EXPECT_NE(c[1].json.substr(c[1].json.find("\"data\"")), a[1].json.substr(a[1].json.find("\"data\"")));

  FoxgloveTopics no_images({false, 80, 0});
  std::vector<FoxgloveTopics::Message> d;
  no_images.encode("/data/image", Packet::make(1, f1), d);
  EXPECT_EQ(d.size(), 1u) << "images = false: the fields only";
}

}  // namespace
}  // namespace skyfix
