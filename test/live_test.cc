// Live sources without hardware: video_capture on a video file written here (OpenCV's MJPEG
// AVI, rendered from the simulator's world) and on a GStreamer test pipeline.
#include <gtest/gtest.h>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "skyfix/sensors/io/csv.h"
#include "skyfix/test/kit/node_runner.h"
#include "skyfix/test/kit/shell.h"
#include "skyfix/test/kit/temp_dir.h"

namespace skyfix {
namespace {

using testing::TempDir;

// 40 frames at 10 fps of a pattern that moves, as a camera would see it.
void write_video(const std::filesystem::path& file, int frames, double fps) {
  cv::VideoWriter w(file.string(), cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps,
                    cv::Size(320, 240));
  ASSERT_TRUE(w.isOpened());
  for (int k = 0; k < frames; ++k) {
    cv::Mat img(240, 320, CV_8UC3, cv::Scalar(40, 90, 60));
    cv::circle(img, {40 + 5 * k, 120}, 20, cv::Scalar(255, 255, 255), -1);
    cv::putText(img, std::to_string(k), {10, 30}, cv::FONT_HERSHEY_SIMPLEX, 1, cv::Scalar(0, 0, 255), 2);
    w.write(img);
  }
}

TEST(Live, VideoCaptureReadsAVideoFileAtItsOwnFrameRate) {
  TempDir dir("live_video");
  write_video(dir / "flight.avi", 40, 10);
  const RunStats s = testing::run_graph_text(R"(
[[node]]
name = "cam"
type = "video_capture"
source = "flight.avi"
start_utc = "2026-06-01T10:00:00Z"
grayscale = true
[[node]]
name = "log"
type = "csv_sink"
path = "frames.csv"
inputs = { in = "cam" }
)",
                                             dir.path());
  const CsvTable t = CsvTable::read(dir / "frames.csv");
  ASSERT_EQ(t.rows(), 40u) << s.table();
  const int tc = t.require_column("timestamp_ns"), w = t.require_column("width"), ch = t.require_column("channels");
  const Timestamp start = *parse_iso8601_utc("2026-06-01T10:00:00Z");
  for (std::size_t i = 0; i < t.rows(); ++i) {
    EXPECT_NEAR(double(*t.integer(i, tc) - start), double(i) * 1e8, 1e6) << "frame " << i << ": stream time, 10 fps";
    EXPECT_EQ(*t.number(i, w), 320);
    EXPECT_EQ(*t.number(i, ch), 1);
  }
}

TEST(Live, VideoCaptureRunsAGStreamerTestPipeline) {
  if (cv::getBuildInformation().find("GStreamer:                   YES") == std::string::npos)
    GTEST_SKIP() << "this OpenCV was built without GStreamer";
  if (testing::run_shell("gst-inspect-1.0 videotestsrc >/dev/null 2>&1").code != 0)
    GTEST_SKIP() << "no videotestsrc (scripts/install-deps.sh installs gstreamer1.0-plugins-base and -tools)";
  TempDir dir("live_gst");
  const RunStats s = testing::run_graph_text(R"(
[[node]]
name = "cam"
type = "video_capture"
source = "videotestsrc num-buffers=25 ! video/x-raw,width=160,height=120,framerate=25/1 ! videoconvert ! appsink"
[[node]]
name = "log"
type = "csv_sink"
path = "frames.csv"
inputs = { in = "cam" }
)",
                                             dir.path());
  const CsvTable t = CsvTable::read(dir / "frames.csv");
  ASSERT_EQ(t.rows(), 25u) << s.table();
  const int tc = t.require_column("timestamp_ns");
  for (std::size_t i = 1; i < t.rows(); ++i)
    EXPECT_EQ(*t.integer(i, tc) - *t.integer(i - 1, tc), 40000000) << "frame count at the caps' 25 fps";
}

TEST(Live, VideoCaptureNamesWhatItCannotOpen) {
  TempDir dir("live_missing");
  try {
    testing::run_graph_text("[[node]]\nname = \"cam\"\ntype = \"video_capture\"\nsource = \"nope.avi\"\nbackend = \"ffmpeg\"\n",
                            dir.path());
    FAIL() << "opened a missing file";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open 'nope.avi'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace skyfix
