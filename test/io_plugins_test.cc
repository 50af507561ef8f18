// The io plugins, each through the NodeRunner and its family's contract suite.
#include <gtest/gtest.h>

#include <exiv2/exiv2.hpp>
#include <opencv2/imgcodecs.hpp>

#include "skyfix/core/msg/basic.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/msg/sensors.h"
#include "skyfix/sensors/io/csv.h"
#include "skyfix/sensors/io/image_folder.h"
#include "skyfix/core/geo/frames.h"
#include "skyfix/test/kit/contracts.h"
#include "skyfix/test/kit/data.h"
#include "skyfix/test/kit/node_runner.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

using testing::NodeRunner;
using testing::TempDir;

void write_frames(const TempDir& dir, int n) {
  std::filesystem::create_directories(dir / "frames");
  for (int i = 0; i < n; ++i) {
    cv::Mat m(24, 32, CV_8UC3, cv::Scalar(i * 10, 0, 255 - i * 10));
    cv::imwrite((dir / "frames" / ("f" + std::to_string(i) + ".png")).string(), m);
  }
}

}  // namespace

TEST(IoPlugins, EveryRegisteredTypeHasAWellFormedContract) {
  testing::ensure_plugins_loaded();
  const auto entries = NodeRegistry::global().entries();
  ASSERT_GE(entries.size(), 8u);
  for (const auto* e : entries) testing::ExpectWellFormedContract(*e);
}

TEST(IoPlugins, SourcesPassTheSourceContract) {
  TempDir dir("sources");
  write_frames(dir, 5);
  dir.write("log.csv", "timestamp_ns,v\n10,1\n20,2\n30,\n40,4\n");
  testing::ExpectSourceContract(R"(type = "signal_source"
rate_hz = 50
duration_s = 1)",
                                50);
  testing::ExpectSourceContract("type = \"image_folder\"\npath = \"frames\"", 5, dir.path().string());
  testing::ExpectSourceContract("type = \"csv_log\"\npath = \"log.csv\"\nscalar = [\"v\"]", 3, dir.path().string());
}

TEST(IoPlugins, FlowNodesPassTheirPacketsThroughUnchanged) {
  testing::ExpectPassthroughContract("type = \"passthrough\"");
  testing::ExpectPassthroughContract("type = \"tee\"\nlevel = \"debug\"");
}

TEST(IoPlugins, ImageFolderUsesNaturalOrderAndRateTimestamps) {
  TempDir dir("frames");
  write_frames(dir, 12);
  NodeRunner r("type = \"image_folder\"\npath = \"frames\"\nrate_hz = 4\nstart_s = 1\ncamera_id = \"down\"",
               dir.path().string());
  r.run();
  const auto& out = r.outputs("image");
  ASSERT_EQ(out.size(), 12u);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto& img = out[i].get<msg::Image>();
    EXPECT_EQ(img.source, "f" + std::to_string(i) + ".png") << "f10 must come after f9";
    EXPECT_EQ(out[i].timestamp(), 1000000000 + Timestamp(i) * 250000000);
    EXPECT_EQ(img.camera_id, "down");
    EXPECT_EQ(img.pixels.cols, 32);
  }
}

TEST(IoPlugins, ImageFolderTakesTimestampsFromACsv) {
  TempDir dir("framecsv");
  write_frames(dir, 3);
  dir.write("times.csv", "image,timestamp_ns\nf2.png,300\nf0.png,100\nf1.png,250\n");
  NodeRunner r("type = \"image_folder\"\npath = \"frames\"\ntimestamps = \"csv\"\ntimestamps_csv = \"times.csv\"",
               dir.path().string());
  r.run();
  const auto& out = r.outputs("image");
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[1].timestamp(), 250);
  EXPECT_EQ(out[1].get<msg::Image>().source, "f1.png");
}

TEST(IoPlugins, ImageFolderTakesTimestampsFromExif) {
  TempDir dir("exif");
  std::filesystem::create_directories(dir / "frames");
  const char* times[] = {"2016:06:23 16:31:59", "2016:06:23 16:32:06"};
  for (int i = 0; i < 2; ++i) {
    const auto f = dir / "frames" / ("a" + std::to_string(i) + ".jpg");
    cv::imwrite(f.string(), cv::Mat(16, 16, CV_8UC3, cv::Scalar(1, 2, 3)));
    auto img = Exiv2::ImageFactory::open(f.string());
    img->readMetadata();
    img->exifData()["Exif.Photo.DateTimeOriginal"] = times[i];
    img->exifData()["Exif.Photo.SubSecTimeOriginal"] = "25";
    img->writeMetadata();
  }
  NodeRunner r("type = \"image_folder\"\npath = \"frames\"\ntimestamps = \"exif\"", dir.path().string());
  r.run();
  const auto& out = r.outputs("image");
  ASSERT_EQ(out.size(), 2u);
  // 2016-06-23T16:31:59.25Z = 1466699519.25 s since the epoch.
  EXPECT_EQ(out[0].timestamp(), 1466699519250000000LL);
  EXPECT_EQ(out[1].timestamp() - out[0].timestamp(), 7000000000LL);
}

TEST(IoPlugins, ImageFolderErrorsSayWhatToDo) {
  TempDir dir("empty");
  std::filesystem::create_directories(dir / "frames");
  NodeRunner r("type = \"image_folder\"\npath = \"frames\"", dir.path().string());
  try {
    r.run();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no images in"), std::string::npos) << e.what();
  }
  NodeRunner bad("type = \"image_folder\"\npath = \"frames\"\ntimestamps = \"csv\"", dir.path().string());
  try {
    bad.run();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("needs timestamps_csv"), std::string::npos) << e.what();
  }
}

TEST(IoPlugins, CsvLogMapsColumnsToTypedStreamsAndSkipsBlankCells) {
  TempDir dir("csvlog");
  dir.write("f.csv",
            "t,gx,gy,gz,ax,ay,az,alt,lat,lon,h\n"
            "0.000,0.1,0.2,0.3,0,0,-9.81,100.5,,,\n"
            "0.005,0.1,0.2,0.3,0,0,-9.81,,,,\n"
            "0.010,0.1,0.2,0.3,0,0,-9.81,100.7,47.1,8.2,500\n");
  NodeRunner r(R"(type = "csv_log"
path = "f.csv"
time_column = "t"
time_unit = "s"
imu = ["gx", "gy", "gz", "ax", "ay", "az"]
baro = ["alt"]
gnss = ["lat", "lon", "h"])",
               dir.path().string());
  r.run();
  ASSERT_EQ(r.outputs("imu").size(), 3u);
  ASSERT_EQ(r.outputs("baro").size(), 2u);
  ASSERT_EQ(r.outputs("gnss").size(), 1u);
  EXPECT_EQ(r.outputs("imu")[1].timestamp(), 5000000);
  EXPECT_DOUBLE_EQ(r.outputs("imu")[0].get<msg::ImuSample>().accel_mps2.z(), -9.81);
  EXPECT_DOUBLE_EQ(r.outputs("baro")[1].get<msg::BaroSample>().altitude_m, 100.7);
  EXPECT_DOUBLE_EQ(r.outputs("gnss")[0].get<msg::GnssFix>().lat_deg, 47.1);
}

TEST(IoPlugins, CsvLogNamesAMissingColumn) {
  TempDir dir("csvlog2");
  dir.write("f.csv", "timestamp_ns,alt\n0,1\n");
  NodeRunner r("type = \"csv_log\"\npath = \"f.csv\"\nbaro = [\"altitude\"]", dir.path().string());
  try {
    r.run();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no column 'altitude'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("columns: timestamp_ns, alt"), std::string::npos) << e.what();
  }
}

TEST(IoPlugins, CsvSinkWritesHeaderAndRows) {
  TempDir dir("csvsink");
  NodeRunner r("type = \"csv_sink\"\npath = \"sub/out.csv\"", dir.path().string());
  r.feed("in", 5, msg::GnssFix{47.5, 8.25, 410, 1.5, 3, 3, 9});
  r.feed("in", 9, msg::GnssFix{47.6, 8.5, 411, 1.5, 3, 3, 9});
  r.run();
  EXPECT_EQ(testing::read_file(dir / "sub/out.csv"),
            "timestamp_ns,lat,lon,alt_m,h_std_m,v_std_m,fix_type,num_sats\n"
            "5,47.5,8.25,410,1.5,3,3,9\n"
            "9,47.6,8.5,411,1.5,3,3,9\n");
}

TEST(IoPlugins, ResampleInterpolatesAtTriggerTimes) {
  NodeRunner r("type = \"resample\"");
  r.feed("trigger", 15, msg::Scalar{0});
  r.feed("trigger", 40, msg::Scalar{0});
  r.feed("signal", 10, msg::Scalar{1});
  r.feed("signal", 20, msg::Scalar{3});
  r.run();
  const auto& out = r.outputs("out");
  ASSERT_EQ(out.size(), 1u) << "t=40 is after the signal ended: no value";
  EXPECT_EQ(out[0].timestamp(), 15);
  EXPECT_DOUBLE_EQ(out[0].get<msg::Scalar>().value, 2.0);
}

TEST(IoPlugins, NaturalSortAndExifDateParsing) {
  EXPECT_TRUE(natural_less("img2.jpg", "img10.jpg"));
  EXPECT_FALSE(natural_less("img10.jpg", "img2.jpg"));
  EXPECT_TRUE(natural_less("a", "b"));
  EXPECT_EQ(parse_exif_datetime("1970:01:01 00:00:01").value(), 1000000000LL);
  EXPECT_FALSE(parse_exif_datetime("not a date").has_value());
}

TEST(IoPlugins, ImageFolderEmitsPhotoMetadataOfRealDjiPhotos) {
  SKYFIX_REQUIRE_DATA(data, "brighton-beach");
  NodeRunner r("type = \"image_folder\"\npath = \"" + (data / "images").string() + "\"\ntimestamps = \"exif\"");
  r.run();
  ASSERT_EQ(r.outputs("image").size(), 18u);
  ASSERT_EQ(r.outputs("gnss").size(), 18u);
  ASSERT_EQ(r.outputs("height").size(), 18u);
  ASSERT_EQ(r.outputs("attitude").size(), 18u);
  const CsvTable t = CsvTable::read(data / "exif_xmp.csv");
  // DJI_0018.JPG is the first frame in time; find its row.
  std::size_t row = 0;
  while (t.cell(row, t.require_column("FileName")) != "DJI_0018.JPG") ++row;
  EXPECT_EQ(r.outputs("image")[0].get<msg::Image>().source, "DJI_0018.JPG");
  EXPECT_NEAR(r.outputs("gnss")[0].get<msg::GnssFix>().lat_deg, *t.number(row, t.require_column("GPSLatitude")), 1e-9);
  EXPECT_NEAR(r.outputs("height")[0].get<msg::BaroSample>().altitude_m, *t.number(row, t.require_column("RelativeAltitude")),
              1e-9);
  // Gimbal pitch -89.9: the camera (gimbal x axis) looks straight down.
  const auto& q = r.outputs("attitude")[0].get<msg::Attitude>().q_world_body;
  EXPECT_LT((q * Eigen::Vector3d::UnitX()).z(), -0.999);
  EXPECT_NEAR(geo::ypr_deg_from_attitude(q).x(), *t.number(row, t.require_column("GimbalYawDegree")), 0.5);
  EXPECT_EQ(r.outputs("gnss")[0].timestamp(), r.outputs("image")[0].timestamp());
}

TEST(IoPlugins, ULogSourceEmitsEveryTopicInTimeOrder) {
  SKYFIX_REQUIRE_DATA(data, "px4-ulog");
  NodeRunner r("type = \"ulog\"\npath = \"" + (data / "sample_log_small.ulg").string() + "\"");
  r.run();
  // Counts from the data set README.
  EXPECT_EQ(r.outputs("imu").size(), 1298u);
  EXPECT_EQ(r.outputs("attitude").size(), 1298u);
  EXPECT_EQ(r.outputs("gnss").size(), 32u);
  EXPECT_EQ(r.outputs("baro").size(), 120u);
  EXPECT_NEAR(r.outputs("gnss").back().get<msg::GnssFix>().lat_deg, 63.41705, 5e-6);
  // At rest: the accelerometer feels gravity straight up the body's -z (FRD), ~1 g.
  const auto& imu = r.outputs("imu")[0].get<msg::ImuSample>();
  EXPECT_NEAR(imu.accel_mps2.norm(), 9.81, 0.3);
  EXPECT_LT(imu.accel_mps2.z(), -9.0);
  // Near level: body z points down in ENU.
  const auto& q = r.outputs("attitude")[0].get<msg::Attitude>().q_world_body;
  EXPECT_LT((q * Eigen::Vector3d::UnitZ()).z(), -0.98);
  EXPECT_EQ(r.node_stats().drops.size(), 0u) << "timestamps strictly increase on every output";
}

}  // namespace skyfix
