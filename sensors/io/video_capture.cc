#include "skyfix/sensors/io/video_capture.h"

#include <time.h>

#include <cctype>
#include <cmath>

#include <opencv2/videoio.hpp>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/msg/message.h"

namespace skyfix {
namespace {

Timestamp monotonic_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return Timestamp(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

bool all_digits(const std::string& s) {
  if (s.empty()) return false;
  for (unsigned char c : s)
    if (!std::isdigit(c)) return false;
  return true;
}

int api_of(const std::string& backend) {
  if (backend == "auto") return cv::CAP_ANY;
  if (backend == "v4l2") return cv::CAP_V4L2;
  if (backend == "ffmpeg") return cv::CAP_FFMPEG;
  if (backend == "gstreamer") return cv::CAP_GSTREAMER;
  if (backend == "mjpeg") return cv::CAP_OPENCV_MJPEG;
  throw Error("video_capture: backend '" + backend + "' is none of auto, v4l2, ffmpeg, gstreamer, mjpeg");
}

}  // namespace

VideoCapture::VideoCapture(const VideoCaptureOptions& o) : o_(o), cap_(std::make_unique<cv::VideoCapture>()) {
  if (o_.timestamps != "auto" && o_.timestamps != "stream" && o_.timestamps != "driver" && o_.timestamps != "host")
    throw Error("video_capture: timestamps '" + o_.timestamps + "' is none of auto, stream, driver, host");
  int api = api_of(o_.backend);
  const bool pipeline = o_.source.find('!') != std::string::npos;
  if (pipeline && api == cv::CAP_ANY) api = cv::CAP_GSTREAMER;
  device_ = all_digits(o_.source) || o_.source.rfind("/dev/video", 0) == 0;
  bool opened = false;
  if (all_digits(o_.source))
    opened = cap_->open(std::stoi(o_.source), api == cv::CAP_ANY ? cv::CAP_V4L2 : api);
  else
    opened = cap_->open(o_.source, api);
  if (!opened || !cap_->isOpened()) {
    std::string hint = device_ ? "is the camera plugged in, and is the user in group video? (v4l2-ctl --list-devices)"
                       : pipeline ? "does the pipeline run with gst-launch-1.0, and end in appsink?"
                       : o_.source.find("://") != std::string::npos ? "is the stream up? (ffprobe URL)"
                                                                    : "does the file exist, and can ffprobe read it?";
    throw Error("video_capture: cannot open '" + o_.source + "' with backend " + o_.backend + ": " + hint);
  }
  if (o_.width > 0) cap_->set(cv::CAP_PROP_FRAME_WIDTH, o_.width);
  if (o_.height > 0) cap_->set(cv::CAP_PROP_FRAME_HEIGHT, o_.height);
  if (o_.fps > 0) cap_->set(cv::CAP_PROP_FPS, o_.fps);
  monotonic_to_utc_ = utc_now_ns() - monotonic_now_ns();
  gstreamer_ = cap_->getBackendName() == "GSTREAMER";
  if (o_.start == 0) o_.start = utc_now_ns();
}

VideoCapture::~VideoCapture() = default;

std::optional<VideoFrame> VideoCapture::read() {
  VideoFrame f;
  if (!cap_->read(f.pixels) || f.pixels.empty()) return std::nullopt;
  const Timestamp host = utc_now_ns();
  const double pos_ms = cap_->get(cv::CAP_PROP_POS_MSEC);
  const bool has_pos = std::isfinite(pos_ms) && (device_ ? pos_ms > 0 : pos_ms >= 0);
  std::string mode = o_.timestamps;
  if (mode == "auto") mode = has_pos ? (device_ ? "driver" : "stream") : "host";
  if ((mode == "driver" || mode == "stream") && !has_pos)
    throw Error("video_capture: '" + o_.source + "' gives no " + mode + " timestamp (timestamps = \"" + mode +
                "\"); use auto or host");
  f.clock = mode;
  if (mode == "driver")
    f.time = static_cast<Timestamp>(std::llround(pos_ms * 1e6)) + monotonic_to_utc_;
  else if (mode == "stream")
    f.time = o_.start + static_cast<Timestamp>(std::llround(pos_ms * 1e6));
  else
    f.time = host;
  // OpenCV 4.6's GStreamer backend answers POS_MSEC with the pipeline's position when asked, not
  // the buffer's PTS (opencv/opencv#19025), so it jitters with the load: its stream time is the
  // frame count at the caps' rate instead.
  const double fps = cap_->get(cv::CAP_PROP_FPS);
  if (mode == "stream" && gstreamer_ && std::isfinite(fps) && fps > 0)
    f.time = o_.start + static_cast<Timestamp>(std::llround(double(frames_) * 1e9 / fps));
  ++frames_;
  // Times strictly increase: a backend that repeats a position steps by one frame period.
  if (f.time <= last_) {
    f.time = last_ + (std::isfinite(fps) && fps > 0 ? seconds_to_ns(1.0 / fps) : 1000000);
  }
  last_ = f.time;
  return f;
}

std::string VideoCapture::describe() const {
  return "backend " + cap_->getBackendName() + ", " + std::to_string(int(cap_->get(cv::CAP_PROP_FRAME_WIDTH))) + "x" +
         std::to_string(int(cap_->get(cv::CAP_PROP_FRAME_HEIGHT))) + " at " +
         format_number(cap_->get(cv::CAP_PROP_FPS)) + " fps";
}

}  // namespace skyfix
