#include "skyfix/sensors/io/foxglove_topics.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "skyfix/core/base/json_writer.h"

namespace skyfix {

int FoxgloveTopics::channel(const std::string& topic, const std::string& schema_name, const std::string& type,
                            const std::string& schema_text) {
  const auto key = std::make_pair(topic, schema_name);
  auto it = index_.find(key);
  if (it != index_.end()) return it->second;
  const int id = static_cast<int>(channels_.size());
  channels_.push_back({topic, schema_name, schema_text, type});
  index_.emplace(key, id);
  return id;
}

std::string FoxgloveTopics::compressed_image(Timestamp t, const FoxgloveViews::View& v) {
  const cv::Mat& m = v.pixels;
  std::string* b64 = nullptr;
  for (auto& j : jpegs_)
    if (j.pixels.data == m.data && j.pixels.rows == m.rows && j.pixels.cols == m.cols && j.pixels.type() == m.type() &&
        j.pixels.step == m.step)
      b64 = &j.base64;
  if (!b64) {
    cv::Mat img = m;
    if (img.depth() != CV_8U) img.convertTo(img, CV_8U);
    if (o_.image_max_px > 0 && std::max(img.rows, img.cols) > o_.image_max_px) {
      const double s = double(o_.image_max_px) / std::max(img.rows, img.cols);
      cv::resize(img, img, cv::Size(), s, s, cv::INTER_AREA);
    }
    std::vector<unsigned char> bytes;
    cv::imencode(".jpg", img, bytes, {cv::IMWRITE_JPEG_QUALITY, o_.jpeg_quality});
    if (jpegs_.size() >= 4) jpegs_.pop_front();
    jpegs_.push_back({m, base64_encode(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()))});
    b64 = &jpegs_.back().base64;
  }
  JsonWriter j;
  j.begin_object();
  foxglove_timestamp(j, t);
  j.field("frame_id", v.frame_id).field("format", "jpeg").key("data").value(*b64);
  return j.end_object().take();
}

void FoxgloveTopics::encode(const std::string& topic, const Packet& p, std::vector<Message>& out) {
  const MessageType& type = *p.type();
  const std::string own = "skyfix." + type.name;
  auto it = index_.find({topic, own});
  const int c = it != index_.end() ? it->second : channel(topic, own, type.name, message_json_schema(type, p.data()));
  out.push_back({c, message_json(type, p.data())});
  if (!type.foxglove) return;
  views_.clear();
  type.foxglove(p.data(), p.timestamp(), views_);
  for (const auto& v : views_.views()) {
    const bool image = !v.pixels.empty();
    if (image && !o_.images) continue;
    const std::string t = topic + "/" + v.suffix;
    const int vc = channel(t, v.schema, type.name, std::string(foxglove_schema(v.schema)));
    out.push_back({vc, image ? compressed_image(p.timestamp(), v) : v.json});
  }
}

}  // namespace skyfix
