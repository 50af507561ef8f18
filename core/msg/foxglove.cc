#include "skyfix/core/msg/foxglove.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

#include "skyfix/core/base/json_writer.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/core/msg/message.h"

namespace skyfix {
namespace {

// JSON Schema fragments of Foxglove's message definitions (https://docs.foxglove.dev/docs/visualization/message-schemas),
// only the fields skyfix writes.
constexpr const char* kTime =
    R"({"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}})";
constexpr const char* kColor =
    R"({"type":"object","title":"foxglove.Color","properties":{"r":{"type":"number"},"g":{"type":"number"},"b":{"type":"number"},"a":{"type":"number"}}})";
constexpr const char* kPoint2 =
    R"({"type":"object","title":"foxglove.Point2","properties":{"x":{"type":"number"},"y":{"type":"number"}}})";

std::string object_schema(std::string_view title, std::string_view description,
                          const std::vector<std::pair<std::string, std::string>>& properties) {
  std::string s = R"({"title":")" + std::string(title) + R"(","description":")" + json_escape(description) +
                  R"(","type":"object","properties":{)";
  for (std::size_t i = 0; i < properties.size(); ++i)
    s += (i ? "," : "") + ("\"" + properties[i].first + "\":" + properties[i].second);
  return s + "}}";
}

std::string array_of(const std::string& item) { return R"({"type":"array","items":)" + item + "}"; }

const std::string& location_fix_schema() {
  static const std::string s = object_schema(
      "foxglove.LocationFix", "A navigation satellite fix for any Global Navigation Satellite System",
      {{"timestamp", kTime},
       {"frame_id", R"({"type":"string"})"},
       {"latitude", R"({"type":"number","description":"degrees"})"},
       {"longitude", R"({"type":"number","description":"degrees"})"},
       {"altitude", R"({"type":"number","description":"metres"})"},
       {"position_covariance",
        R"({"type":"array","items":{"type":"number"},"minItems":9,"maxItems":9,"description":"m^2, east/north/up, row-major"})"},
       {"position_covariance_type",
        R"({"title":"foxglove.PositionCovarianceType","oneOf":[{"title":"UNKNOWN","const":0},{"title":"APPROXIMATED","const":1},{"title":"DIAGONAL_KNOWN","const":2},{"title":"KNOWN","const":3}]})"}});
  return s;
}

const std::string& pose_in_frame_schema() {
  static const std::string vec3 =
      R"({"type":"object","title":"foxglove.Vector3","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}})";
  static const std::string quat =
      R"({"type":"object","title":"foxglove.Quaternion","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}})";
  static const std::string pose = R"({"type":"object","title":"foxglove.Pose","properties":{"position":)" + vec3 +
                                  R"(,"orientation":)" + quat + "}}";
  static const std::string s = object_schema("foxglove.PoseInFrame", "A timestamped pose for an object or reference frame in 3D space",
                                             {{"timestamp", kTime}, {"frame_id", R"({"type":"string"})"}, {"pose", pose}});
  return s;
}

const std::string& compressed_image_schema() {
  static const std::string s = object_schema(
      "foxglove.CompressedImage", "A compressed image",
      {{"timestamp", kTime},
       {"frame_id", R"({"type":"string"})"},
       {"data", R"({"type":"string","contentEncoding":"base64"})"},
       {"format", R"({"type":"string","description":"jpeg, png, webp or avif"})"}});
  return s;
}

const std::string& image_annotations_schema() {
  static const std::string points = object_schema(
      "foxglove.PointsAnnotation", "An array of points on a 2D image",
      {{"timestamp", kTime},
       {"type",
        R"({"title":"foxglove.PointsAnnotationType","oneOf":[{"title":"UNKNOWN","const":0},{"title":"POINTS","const":1},{"title":"LINE_LOOP","const":2},{"title":"LINE_STRIP","const":3},{"title":"LINE_LIST","const":4}]})"},
       {"points", array_of(kPoint2)},
       {"outline_color", kColor},
       {"outline_colors", array_of(kColor)},
       {"fill_color", kColor},
       {"thickness", R"({"type":"number"})"}});
  static const std::string texts = object_schema("foxglove.TextAnnotation", "A text label on a 2D image",
                                                 {{"timestamp", kTime},
                                                  {"position", kPoint2},
                                                  {"text", R"({"type":"string"})"},
                                                  {"font_size", R"({"type":"number"})"},
                                                  {"text_color", kColor},
                                                  {"background_color", kColor}});
  static const std::string s = object_schema("foxglove.ImageAnnotations", "Array of annotations for a 2D image",
                                             {{"circles", array_of(R"({"type":"object"})")},
                                              {"points", array_of(points)},
                                              {"texts", array_of(texts)}});
  return s;
}

void color(JsonWriter& j, const cv::Scalar& c) {
  j.begin_object().field("r", c[0]).field("g", c[1]).field("b", c[2]).field("a", c[3]).end_object();
}

// A cell that is a JSON number as written: -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)?
bool is_json_number(const std::string& c) {
  std::size_t i = 0;
  auto digits = [&] {
    const std::size_t from = i;
    while (i < c.size() && std::isdigit(static_cast<unsigned char>(c[i]))) ++i;
    return i > from;
  };
  if (i < c.size() && c[i] == '-') ++i;
  if (i < c.size() && c[i] == '0') ++i;
  else if (!digits()) return false;
  if (i < c.size() && c[i] == '.' && (++i, !digits())) return false;
  if (i < c.size() && (c[i] == 'e' || c[i] == 'E')) {
    ++i;
    if (i < c.size() && (c[i] == '+' || c[i] == '-')) ++i;
    if (!digits()) return false;
  }
  return i == c.size();
}

// A cell that reads as a number some other way ("+5", "5.", "inf"): its value, else NaN.
double other_number(const std::string& c) {
  if (c.empty()) return NAN;
  char* end = nullptr;
  const double v = std::strtod(c.c_str(), &end);
  return end == c.c_str() + c.size() ? v : NAN;
}

bool is_number(const std::string& c) { return is_json_number(c) || std::isfinite(other_number(c)); }

std::vector<std::string> columns_of(const MessageType& type) {
  std::vector<std::string> h;
  type.csv_header(h);
  return h;
}

}  // namespace

std::string_view foxglove_schema(std::string_view name) {
  if (name == "foxglove.LocationFix") return location_fix_schema();
  if (name == "foxglove.PoseInFrame") return pose_in_frame_schema();
  if (name == "foxglove.CompressedImage") return compressed_image_schema();
  if (name == "foxglove.ImageAnnotations") return image_annotations_schema();
  return {};
}

void foxglove_timestamp(JsonWriter& j, Timestamp t) {
  const std::int64_t ns = std::max<std::int64_t>(0, t);
  j.key("timestamp").begin_object().field("sec", ns / 1000000000).field("nsec", ns % 1000000000).end_object();
}

std::string foxglove_location_fix(Timestamp t, std::string_view frame_id, double lat_deg, double lon_deg, double alt_m,
                                  const Eigen::Matrix3d& cov, bool diagonal_only) {
  JsonWriter j;
  j.begin_object();
  foxglove_timestamp(j, t);
  j.field("frame_id", frame_id).field("latitude", lat_deg).field("longitude", lon_deg);
  j.field("altitude", std::isfinite(alt_m) ? alt_m : 0.0);
  j.key("position_covariance").begin_array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) j.value(cov.allFinite() ? cov(r, c) : 0.0);
  j.end_array();
  j.field("position_covariance_type", cov.allFinite() ? (diagonal_only ? 2 : 3) : 0);
  return j.end_object().take();
}

std::string foxglove_pose_in_frame(Timestamp t, std::string_view frame_id, const Eigen::Vector3d& p,
                                   const Eigen::Quaterniond& q) {
  JsonWriter j;
  j.begin_object();
  foxglove_timestamp(j, t);
  j.field("frame_id", frame_id).key("pose").begin_object();
  j.key("position").begin_object().field("x", p.x()).field("y", p.y()).field("z", std::isfinite(p.z()) ? p.z() : 0.0).end_object();
  j.key("orientation").begin_object().field("x", q.x()).field("y", q.y()).field("z", q.z()).field("w", q.w()).end_object();
  return j.end_object().end_object().take();
}

Eigen::Quaterniond enu_orientation(double heading_deg, double pitch_deg, double roll_deg) {
  const double d = M_PI / 180;
  const double yaw = std::isfinite(heading_deg) ? (90 - heading_deg) * d : 0;
  const double pitch = std::isfinite(pitch_deg) ? pitch_deg * d : 0;
  const double roll = std::isfinite(roll_deg) ? roll_deg * d : 0;
  // Body x forward, y left, z up: nose up is a negative turn about y, right wing down a positive one about x.
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
}

std::string foxglove_image_annotations(Timestamp t, const std::vector<AnnotationPoints>& sets, std::string_view text) {
  JsonWriter j;
  j.begin_object().key("circles").begin_array().end_array().key("points").begin_array();
  for (const auto& s : sets) {
    if (s.points.empty()) continue;
    j.begin_object();
    foxglove_timestamp(j, t);
    j.field("type", 1).key("points").begin_array();
    for (const auto& p : s.points) j.begin_object().field("x", double(p.x)).field("y", double(p.y)).end_object();
    j.end_array();
    const cv::Scalar first = s.colors.empty() ? cv::Scalar(1, 1, 0, 1) : s.colors.front();
    j.key("outline_color");
    color(j, first);
    if (s.colors.size() == s.points.size()) {
      j.key("outline_colors").begin_array();
      for (const auto& c : s.colors) color(j, c);
      j.end_array();
    }
    j.key("fill_color");
    color(j, first);
    j.field("thickness", s.size).end_object();
  }
  j.end_array().key("texts").begin_array();
  if (!text.empty()) {
    j.begin_object();
    foxglove_timestamp(j, t);
    j.key("position").begin_object().field("x", 8.0).field("y", 20.0).end_object();
    j.field("text", text).field("font_size", 16.0).key("text_color");
    color(j, {1, 1, 1, 1});
    j.key("background_color");
    color(j, {0, 0, 0, 0.6});
    j.end_object();
  }
  return j.end_array().end_object().take();
}

std::string message_json(const MessageType& type, const void* message) {
  JsonWriter j;
  if (!type.csv_row) return j.begin_object().field("message_type", type.name).end_object().take();
  const std::vector<std::string> h = columns_of(type);
  std::vector<std::string> cells;
  type.csv_row(message, cells);
  auto row = [&](std::size_t at, std::size_t width) {
    j.begin_object();
    for (std::size_t k = 0; k < width && at + k < cells.size(); ++k) {
      const std::string name = k < h.size() ? h[k] : "v" + std::to_string(k);
      const std::string& c = cells[at + k];
      j.key(name);
      if (c.empty()) j.null();
      else if (is_json_number(c)) j.raw(c);  // as written: an integer keeps every digit
      else if (std::isfinite(other_number(c))) j.value(other_number(c));
      else j.value(c);  // text, and "inf", which JSON has no number for
    }
    j.end_object();
  };
  if (type.csv_multi_row && !h.empty()) {
    j.begin_object().key("rows").begin_array();
    for (std::size_t at = 0; at + h.size() <= cells.size(); at += h.size()) row(at, h.size());
    j.end_array();
    return j.end_object().take();
  }
  row(0, cells.size());  // a single row: its fields, not a nested object
  return j.take();
}

std::string message_json_schema(const MessageType& type, const void* first) {
  std::vector<std::pair<std::string, std::string>> props;
  if (!type.csv_row) {
    props.push_back({"message_type", R"({"type":"string","description":"this type has no fields to record"})"});
  } else {
    std::vector<std::string> h = columns_of(type);
    std::vector<std::string> cells;
    if (first) type.csv_row(first, cells);
    if (!type.csv_multi_row)
      for (std::size_t k = h.size(); k < cells.size(); ++k) h.push_back("v" + std::to_string(k));
    const std::vector<std::string> text = split(type.csv_text, ',');
    std::string row;
    for (std::size_t k = 0; k < h.size(); ++k) {
      bool is_text = std::find(text.begin(), text.end(), h[k]) != text.end();
      if (!is_text && type.csv_text.empty() && k < cells.size()) is_text = !cells[k].empty() && !is_number(cells[k]);
      row += (k ? "," : "") + ("\"" + json_escape(h[k]) + "\":" + (is_text ? R"({"type":"string"})" : R"({"type":"number"})"));
    }
    row = R"({"type":"object","properties":{)" + row + "}}";
    if (type.csv_multi_row) props.push_back({"rows", array_of(row)});
    else return R"({"title":"skyfix.)" + type.name + R"(","description":")" + json_escape(type.doc) +
                R"(","type":"object","properties":)" + row.substr(row.find("\"properties\":") + 13, std::string::npos);
  }
  return object_schema("skyfix." + type.name, type.doc, props);
}

}  // namespace skyfix
