// The recording plugin: mcap_sink (an MCAP file) and foxglove_server (a live Foxglove
// connection), both recorders (core/graph/node.h) over sensors/io/foxglove_topics.h.
#pragma once

#include <string>
#include <vector>

#include "skyfix/core/graph/node_type.h"
#include "skyfix/plugins/recording/packet_queue.h"
#include "skyfix/sensors/io/foxglove_topics.h"

namespace skyfix::recording {

NodeType mcap_sink_type();
NodeType foxglove_server_type();

// Which ports a recorder takes: entries "NODE.PORT" or "NODE" (all its ports); none: every port.
class PortSelection {
 public:
  PortSelection(std::vector<std::string> ports, std::vector<std::string> exclude);
  bool wants(const std::string& node, const std::string& port);
  // Warns of entries that matched no port of the graph (a typo records nothing).
  void warn_unmatched(const std::string& who) const;

 private:
  static bool matches(const std::string& entry, const std::string& node, const std::string& port);
  std::vector<std::string> ports_, exclude_;
  std::vector<char> used_;
};

// What both recorders do: take the chosen ports (record_port), queue their packets (record)
// and, on the queue's thread, turn each into its Foxglove topics' messages for send().
// A subclass calls start() in open() and stop() first in close() and in its destructor.
class TopicRecorder : public Node {
 public:
  int record_port(const RecordedPort& port) override;
  void record(int channel, const Packet& p) override { queue_.push(channel, p); }

 protected:
  TopicRecorder(std::string who, const std::vector<std::string>& ports, const std::vector<std::string>& exclude,
                const FoxgloveTopicsOptions& images, std::size_t queue, bool lossless)
      : who_(std::move(who)), select_(ports, exclude), topics_(images), queue_(queue, lossless) {}
  void start();
  void stop();
  // `out`: the packet's messages; `channels`: every channel so far (those new since the last
  // call are at the end). An exception is logged once; the recording goes on.
  virtual void send(const Packet& p, const std::vector<FoxgloveTopics::Message>& out,
                    const std::vector<FoxgloveTopics::Channel>& channels) = 0;
  const std::string& who() const { return who_; }
  std::uint64_t queue_dropped() const { return queue_.dropped(); }

 private:
  std::string who_;
  PortSelection select_;
  FoxgloveTopics topics_;  // the queue thread's
  std::vector<std::string> ports_;
  std::vector<FoxgloveTopics::Message> out_;
  bool warned_ = false, stopped_ = false;
  PacketQueue queue_;
};

template <class O>
void declare_port_selection(Schema<O>& s, std::vector<std::string> O::*ports, std::vector<std::string> O::*exclude,
                            const char* what) {
  s.param("ports", ports)
      .doc(std::string("the ports ") + what + ": \"NODE.PORT\" or \"NODE\" (all its outputs); empty: every port of the graph");
  s.param("exclude", exclude).doc("ports left out, written as in `ports`");
}

template <class O>
void declare_image_options(Schema<O>& s, bool O::*images, int O::*quality, int O::*max_px) {
  s.param("images", images).doc("send images (Image ports) as foxglove.CompressedImage JPEGs; false: their fields only");
  s.param("jpeg_quality", quality).range(1, 100).doc("JPEG quality of the images");
  s.param("image_max_px", max_px).min(0).unit("px").doc("scale images down to this longer side; 0: full size");
}

}  // namespace skyfix::recording
