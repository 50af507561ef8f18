// Packets as Foxglove topics: what mcap_sink records and foxglove_server sends (docs/foxglove.md).
//
//   FoxgloveTopics topics({});
//   std::vector<FoxgloveTopics::Message> out;
//   topics.encode("/map/fix", packet, out);   // the message's own JSON, then each view
//   topics.channels()[out[0].channel];        // its topic, schema name and JSON Schema
//
// A packet on the port topic T gives the message's own JSON on T (schema "skyfix.<Type>", from
// its tabular form) and each of its type's Foxglove views on "T/<suffix>" (foxglove.h); image
// views are encoded as JPEG here. Channels are made as they are first needed, so their list
// only grows; channel k is channels()[k].
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "skyfix/core/msg/foxglove.h"
#include "skyfix/core/msg/packet.h"

namespace skyfix {

struct FoxgloveTopicsOptions {
  bool images = true;     // image views (foxglove.CompressedImage); false: none
  int jpeg_quality = 80;  // 1..100
  int image_max_px = 0;   // an image's longer side is scaled down to this; 0: full size
};

class FoxgloveTopics {
 public:
  struct Channel {
    std::string topic, schema_name, schema;  // JSON messages, schema encoding "jsonschema"
    std::string message_type;                // the skyfix type it came from
  };
  struct Message {
    int channel = -1;
    std::string json;
  };

  explicit FoxgloveTopics(const FoxgloveTopicsOptions& o) : o_(o) {}
  // Appends the messages `p` makes on `topic` to `out`.
  void encode(const std::string& topic, const Packet& p, std::vector<Message>& out);
  const std::vector<Channel>& channels() const { return channels_; }

 private:
  int channel(const std::string& topic, const std::string& schema_name, const std::string& type,
              const std::string& schema_text);
  std::string compressed_image(Timestamp t, const FoxgloveViews::View& v);

  FoxgloveTopicsOptions o_;
  std::vector<Channel> channels_;
  std::map<std::pair<std::string, std::string>, int> index_;  // (topic, schema name) -> channel
  // The last few images' JPEGs (base64) by pixel buffer: one frame on several ports is encoded
  // once. The entry holds the cv::Mat, so its buffer cannot be freed and reused by a later frame.
  struct Jpeg {
    cv::Mat pixels;
    std::string base64;
  };
  std::deque<Jpeg> jpegs_;
  FoxgloveViews views_;
};

}  // namespace skyfix
