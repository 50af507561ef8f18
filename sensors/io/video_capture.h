// Live and recorded video through OpenCV's VideoCapture: a V4L2 device ("0", "/dev/video0"), a
// video file, an RTSP/HTTP URL, or a GStreamer pipeline ending in appsink.
//
//   VideoCapture cap({.source = "/dev/video0", .width = 1280, .height = 720});
//   while (auto f = cap.read()) use(f->pixels, f->time);
//
// Frame times (UTC nanoseconds, the time base of `[executor] clock = "utc"`), `timestamps`:
//   auto       a device: the driver's buffer time when it gives one (V4L2: CLOCK_MONOTONIC,
//              mapped to UTC by the offset read at open), else the host clock at capture;
//              a file, URL or pipeline: the stream's own time (its PTS, CAP_PROP_POS_MSEC)
//              after `start`, else the host clock. A GStreamer pipeline: the frame count
//              at its caps' frame rate (OpenCV 4.6 cannot read a buffer's PTS there; a
//              live pipeline that may drop frames should use host).
// Times strictly increase: where a backend repeats one, the frame gets the last plus one frame period.
//   stream     the stream's time after `start` (a file played at its own rate).
//   driver     the driver's monotonic time mapped to UTC; frames without one are refused.
//   host       the host clock when the frame was read (includes the USB/driver latency).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "skyfix/core/base/time.h"

namespace cv {
class VideoCapture;
}

namespace skyfix {

struct VideoCaptureOptions {
  std::string source = "0";
  std::string backend = "auto";     // auto, v4l2, ffmpeg, gstreamer, mjpeg (OpenCV's own AVI reader)
  int width = 0, height = 0;        // a size to ask the device for (0: its default)
  double fps = 0;                   // a frame rate to ask for (0: its default)
  std::string timestamps = "auto";  // auto, stream, driver, host (above)
  Timestamp start = 0;              // stream time zero in UTC ns; 0: the host clock at open
};

struct VideoFrame {
  cv::Mat pixels;      // BGR, or gray when the stream is
  Timestamp time = 0;  // UTC ns
  std::string clock;   // which clock gave `time`: "stream", "driver", "host"
};

class VideoCapture {
 public:
  // Opens the source. Throws Error naming it, the backend, and what to check.
  explicit VideoCapture(const VideoCaptureOptions& o);
  ~VideoCapture();

  // The next frame; nullopt at the end of a file or when the device is gone.
  std::optional<VideoFrame> read();
  // "backend FFMPEG, 640x480 at 30 fps" for the log.
  std::string describe() const;
  bool is_device() const { return device_; }

 private:
  VideoCaptureOptions o_;
  std::unique_ptr<cv::VideoCapture> cap_;
  bool device_ = false;
  Timestamp monotonic_to_utc_ = 0;  // add to a CLOCK_MONOTONIC time to get UTC
  Timestamp last_ = 0;
  bool gstreamer_ = false;
  std::int64_t frames_ = 0;
};

}  // namespace skyfix
