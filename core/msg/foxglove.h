// Foxglove views: what a message looks like in Foxglove's well-known JSON schemas
// (docs/foxglove.md). A message type declares its views beside its other traits:
//
//   template <> struct MessageTraits<msg::GnssFix> {
//     ...
//     static void foxglove(const msg::GnssFix& m, Timestamp t, FoxgloveViews& v) {
//       v.add("fix", "foxglove.LocationFix", foxglove_location_fix(t, "gnss", m.lat_deg, ...));
//     }
//   };
//
// Recorders (mcap_sink, foxglove_server) write every message as its own JSON on the port's
// topic (`message_json`, from the type's tabular form; a type without one still gets a
// record) and each view on "<topic>/<suffix>". A new message type records without touching them.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <string>
#include <string_view>
#include <vector>

#include "skyfix/core/base/time.h"

namespace skyfix {

struct MessageType;
class JsonWriter;

class FoxgloveViews {
 public:
  struct View {
    std::string suffix;    // the topic is "<port topic>/<suffix>"
    std::string schema;    // a well-known schema name, "foxglove.LocationFix"
    std::string json;      // the message; empty for an image view
    cv::Mat pixels;        // an image view: the recorder encodes it as foxglove.CompressedImage
    std::string frame_id;  // an image view's frame
  };
  // A view in one of the schemas foxglove_schema() knows.
  void add(std::string suffix, std::string schema, std::string json) {
    views_.push_back({std::move(suffix), std::move(schema), std::move(json), {}, {}});
  }
  // An image, as foxglove.CompressedImage (JPEG). Shares the pixels.
  void add_image(std::string suffix, cv::Mat pixels, std::string frame_id) {
    views_.push_back({std::move(suffix), "foxglove.CompressedImage", {}, std::move(pixels), std::move(frame_id)});
  }
  const std::vector<View>& views() const { return views_; }
  void clear() { views_.clear(); }

 private:
  std::vector<View> views_;
};

// The JSON Schema of a well-known Foxglove schema skyfix writes (foxglove.LocationFix,
// PoseInFrame, CompressedImage, ImageAnnotations); empty when unknown.
std::string_view foxglove_schema(std::string_view name);

// "timestamp": {"sec", "nsec"} (a time before the epoch is written as 0).
void foxglove_timestamp(JsonWriter& j, Timestamp t);

// A foxglove.LocationFix. `covariance_enu` (m^2, east/north/up) may be NaN: unknown.
// `diagonal_only`: the covariance's off-diagonal terms are not known.
std::string foxglove_location_fix(Timestamp t, std::string_view frame_id, double lat_deg, double lon_deg,
                                  double alt_m, const Eigen::Matrix3d& covariance_enu, bool diagonal_only = false);
// A foxglove.PoseInFrame.
std::string foxglove_pose_in_frame(Timestamp t, std::string_view frame_id, const Eigen::Vector3d& position,
                                   const Eigen::Quaterniond& orientation);
// The orientation of a vehicle in ENU (x east, y north, z up; body x forward, y left, z up)
// from a compass heading and aerospace pitch and roll in degrees; NaN pitch or roll count as 0.
Eigen::Quaterniond enu_orientation(double heading_deg, double pitch_deg, double roll_deg);

// A foxglove.ImageAnnotations of points over an image: `points` in its pixels, coloured by
// `colors` (RGBA 0..1, one per point, or one for all), and a line of text at the top left.
struct AnnotationPoints {
  std::vector<cv::Point2f> points;
  std::vector<cv::Scalar> colors;  // r, g, b, a
  double size = 4;
};
std::string foxglove_image_annotations(Timestamp t, const std::vector<AnnotationPoints>& sets, std::string_view text);

// A message as its own JSON: the type's tabular columns as fields (a number where the cell is
// one, else a string; an empty cell is null), under {"rows": [...]} for a multi-row type. A
// type with no tabular form gives {"message_type": name}: recorded, never dropped.
std::string message_json(const MessageType& type, const void* message);
// The JSON Schema of message_json's output, named "skyfix.<Type>": the columns typed as the
// type declares (MessageTraits::kCsvText names its text columns), else by `first`'s cells.
std::string message_json_schema(const MessageType& type, const void* first);

}  // namespace skyfix
