// Image: one camera frame. The pixels are a cv::Mat shared by reference; a packet copy
// never copies pixels. The packet timestamp is the middle of the exposure.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "skyfix/core/msg/csv_cells.h"
#include "skyfix/core/msg/foxglove.h"
#include "skyfix/core/msg/message.h"

namespace skyfix::msg {

struct Image {
  cv::Mat pixels;                 // 8-bit gray or BGR, as decoded
  cv::Mat mask;                   // CV_8U, non-zero where pixels are valid (a map raster's alpha); empty: all
  std::string camera_id;          // which camera of the rig took it
  double exposure_s = 0;          // exposure duration (0 when unknown)
  std::string source;             // file name or stream the frame came from (for outputs and logs)
  double focal_px = 0;            // focal length in pixels of these pixels (0: unknown); scales with resizing
  double gsd_m = 0;               // ground metres per pixel at the nadir, when known (ground_scale sets it)
  // A request to feature extractors: also extract on this many octave levels below the image
  // (each half the size of the one before), for a scale search when gsd_m is unknown. 0: none.
  int scale_levels = 0;
};

}  // namespace skyfix::msg

namespace skyfix {

template <>
struct MessageTraits<msg::Image> {
  static constexpr const char* kName = "Image";
  static constexpr const char* kDoc = "a camera frame (cv::Mat, shared), with camera id and exposure";
  static void csv_header(std::vector<std::string>& c) {
    c.insert(c.end(), {"camera_id", "source", "width", "height", "channels", "exposure_s"});
  }
  static constexpr const char* kCsvText = "camera_id,source";
  // "image": foxglove.CompressedImage (JPEG).
  static void foxglove(const msg::Image& m, Timestamp, FoxgloveViews& v) {
    if (!m.pixels.empty()) v.add_image("image", m.pixels, m.camera_id.empty() ? "camera" : m.camera_id);
  }
  static void csv_row(const msg::Image& m, std::vector<std::string>& c) {
    c.push_back(m.camera_id);
    c.push_back(m.source);
    push_cells(c, {double(m.pixels.cols), double(m.pixels.rows), double(m.pixels.channels()), m.exposure_s});
  }
};

}  // namespace skyfix
