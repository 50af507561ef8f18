// mcap_sink: records the packets of any set of ports to an MCAP file, as Foxglove topics
// (sensors/io/foxglove_topics.h, sensors/io/mcap_writer.h). A recorder node: it has no input
// ports, the executor hands it what the other nodes emit (core/graph/node.h, record_port).
// `skyfix run --record FILE.mcap` adds one to any graph.
#include "skyfix/core/base/log.h"
#include "skyfix/plugins/recording/recording_nodes.h"
#include "skyfix/sensors/io/mcap_writer.h"

namespace skyfix::recording {
namespace {

class McapSink final : public TopicRecorder {
 public:
  struct Options {
    std::filesystem::path path;
    std::vector<std::string> ports;
    std::vector<std::string> exclude;
    std::string compression = "zstd";
    int chunk_kb = 1024;
    bool images = true;
    int jpeg_quality = 80;
    int image_max_px = 0;
    int queue = 256;
    static void declare(Schema<Options>& s) {
      s.param("path", &Options::path).writes_file().required().doc("the MCAP file; parent directories are created");
      declare_port_selection(s, &Options::ports, &Options::exclude, "recorded");
      s.param("compression", &Options::compression)
          .choices({"zstd", "lz4", "none"})
          .doc("chunk compression (zstd or lz4 when built with them; otherwise none, with a warning)");
      s.param("chunk_kb", &Options::chunk_kb).range(16, 1 << 20).unit("KiB").doc("uncompressed bytes per chunk");
      declare_image_options(s, &Options::images, &Options::jpeg_quality, &Options::image_max_px);
      s.param("queue", &Options::queue)
          .range(1, 1 << 20)
          .unit("packets")
          .doc("packets waiting for the writer thread before the graph waits for it (nothing is dropped)");
    }
  };
  static constexpr const char* kType = "mcap_sink";
  static void declare(ContractBuilder& c) {
    c.doc("records any set of ports to an MCAP file for Foxglove: images, fixes on the map, every message as JSON")
        .description(
            "A recorder: it has no inputs; the executor hands it every packet the chosen ports emit (all of them by "
            "default). Each port is the topic /NODE/PORT, its messages as JSON with a schema of their own; images, "
            "fixes, poses and matches also go to /NODE/PORT/image (foxglove.CompressedImage), .../fix "
            "(foxglove.LocationFix), .../pose (foxglove.PoseInFrame) and .../annotations (foxglove.ImageAnnotations). "
            "Log and publish times are the sensor times. A full disk ends the file at the last complete chunk with a "
            "valid summary. docs/foxglove.md.")
        .recorder();
  }

  McapSink(const Options& o, const NodeContext& ctx)
      : TopicRecorder("mcap_sink '" + ctx.name + "'", o.ports, o.exclude, {o.images, o.jpeg_quality, o.image_max_px},
                      static_cast<std::size_t>(o.queue), true),
        o_(o) {}
  ~McapSink() override { stop(); }

  void open() override {
    McapOptions mo;
    mo.compression = o_.compression == "none" ? "" : o_.compression;
    mo.chunk_bytes = static_cast<std::size_t>(o_.chunk_kb) * 1024;
    writer_ = std::make_unique<McapWriter>(o_.path, mo);
    if (writer_->compression() != mo.compression)
      SKYFIX_LOG_WARN("{}: {} compression is not built in; chunks are not compressed", who(), o_.compression);
    start();
  }

  void close(Outputs&) override {
    stop();
    if (!writer_) return;
    writer_->close();
    if (writer_->failed())
      SKYFIX_LOG_ERROR("{}: {}; {} is complete up to there ({} messages), {} later messages were not written", who(),
                       writer_->error(), o_.path.string(), writer_->messages(), writer_->dropped());
    else
      SKYFIX_LOG_INFO("{}: {} messages on {} topics, {:.1f} MB ({}) in {}", who(), writer_->messages(),
                      mcap_channels_.size(), double(writer_->bytes()) / 1e6,
                      writer_->compression().empty() ? "uncompressed" : writer_->compression(), o_.path.string());
  }

 private:
  void send(const Packet& p, const std::vector<FoxgloveTopics::Message>& out,
            const std::vector<FoxgloveTopics::Channel>& channels) override {
    for (; mcap_channels_.size() < channels.size();) {
      const auto& c = channels[mcap_channels_.size()];
      const auto schema = writer_->add_schema(c.schema_name, "jsonschema", c.schema);
      mcap_channels_.push_back(writer_->add_channel(c.topic, schema, "json", {{"skyfix_type", c.message_type}}));
    }
    const auto t = static_cast<std::uint64_t>(std::max<Timestamp>(0, p.timestamp()));
    for (const auto& m : out)
      writer_->write(mcap_channels_[static_cast<std::size_t>(m.channel)], t, t, m.json.data(), m.json.size());
  }

  Options o_;
  std::unique_ptr<McapWriter> writer_;
  std::vector<std::uint16_t> mcap_channels_;  // FoxgloveTopics channel -> MCAP channel id
};

}  // namespace

NodeType mcap_sink_type() { return make_node_type<McapSink>(); }

}  // namespace skyfix::recording
