// foxglove_server: a live Foxglove connection to a running pipeline (sensors/io/foxglove_server.h)
// with the same topics as mcap_sink (sensors/io/foxglove_topics.h). A recorder node: no input
// ports; the executor hands it what the chosen ports emit. Opt-in: a graph has no listener
// unless it declares this node (or `skyfix run --foxglove`).
#include "skyfix/core/base/log.h"
#include "skyfix/plugins/recording/recording_nodes.h"
#include "skyfix/sensors/io/foxglove_server.h"

namespace skyfix::recording {
namespace {

class FoxgloveServerNode final : public TopicRecorder {
 public:
  struct Options {
    std::string host = "127.0.0.1";
    int port = 8765;
    bool allow_remote = false;
    std::vector<std::string> ports;
    std::vector<std::string> exclude;
    bool images = true;
    int jpeg_quality = 70;
    int image_max_px = 960;
    int queue = 64;
    int client_queue_mb = 32;
    static void declare(Schema<Options>& s) {
      s.param("host", &Options::host)
          .doc("the address to listen on: loopback by default; any other address needs allow_remote = true");
      s.param("port", &Options::port).range(0, 65535).doc("the TCP port (ws://HOST:PORT); 0: any free port, logged");
      s.param("allow_remote", &Options::allow_remote)
          .doc("allow a non-loopback host (the protocol has no authentication: only on a network you trust)");
      declare_port_selection(s, &Options::ports, &Options::exclude, "served");
      declare_image_options(s, &Options::images, &Options::jpeg_quality, &Options::image_max_px);
      s.param("queue", &Options::queue)
          .range(1, 1 << 20)
          .unit("packets")
          .doc("packets waiting to be encoded; beyond it the oldest are dropped (a live view never holds the pipeline)");
      s.param("client_queue_mb", &Options::client_queue_mb)
          .range(1, 4096)
          .unit("MB")
          .doc("bytes waiting for one slow client; beyond it its oldest messages are dropped");
    }
  };
  static constexpr const char* kType = "foxglove_server";
  static void declare(ContractBuilder& c) {
    c.doc("serves the pipeline live to Foxglove over the Foxglove WebSocket protocol (loopback unless allowed)")
        .description(
            "A recorder: no inputs; the executor hands it every packet the chosen ports emit (all by default), and "
            "it serves them as the topics mcap_sink records (/NODE/PORT and its Foxglove views) to every connected "
            "client that subscribes. Listens on 127.0.0.1:8765 by default; a non-loopback host is refused unless "
            "allow_remote = true. A slow client loses its oldest messages; a client that sends garbage gets a "
            "status message or is disconnected, and the run goes on. docs/foxglove.md.")
        .recorder();
  }

  FoxgloveServerNode(const Options& o, const NodeContext& ctx)
      : TopicRecorder("foxglove_server '" + ctx.name + "'", o.ports, o.exclude,
                      {o.images, o.jpeg_quality, o.image_max_px}, static_cast<std::size_t>(o.queue), false),
        o_(o) {}
  ~FoxgloveServerNode() override { stop(); }

  void open() override {
    FoxgloveServerOptions so;
    so.host = o_.host;
    so.port = o_.port;
    so.allow_remote = o_.allow_remote;
    so.client_queue_bytes = static_cast<std::size_t>(o_.client_queue_mb) << 20;
    server_ = std::make_unique<FoxgloveServer>(so);
    start();
  }

  void close(Outputs&) override {
    stop();
    if (!server_) return;
    if (queue_dropped() || server_->dropped())
      SKYFIX_LOG_INFO("{}: {} packets not encoded in time, {} messages not sent to slow clients", who(),
                      queue_dropped(), server_->dropped());
    server_.reset();
  }

 private:
  void send(const Packet& p, const std::vector<FoxgloveTopics::Message>& out,
            const std::vector<FoxgloveTopics::Channel>& channels) override {
    for (; advertised_ < channels.size(); ++advertised_) {
      const auto& c = channels[advertised_];
      server_->advertise(static_cast<int>(advertised_), c.topic, c.schema_name, c.schema);
    }
    for (const auto& m : out) server_->publish(m.channel, p.timestamp(), m.json);
  }

  Options o_;
  std::unique_ptr<FoxgloveServer> server_;
  std::size_t advertised_ = 0;
};

}  // namespace

NodeType foxglove_server_type() { return make_node_type<FoxgloveServerNode>(); }

}  // namespace skyfix::recording
