// Links between graphs: udp_sink sends packets, udp_source receives them. Several graphs —
// in one process (`skyfix run a.toml b.toml`) or on several vehicles — become one system.
//
// One datagram per packet: "SKYF", version (1 byte), kind (0 data, 1 end of stream),
// sequence number (u32), type name, timestamp (i64 ns), payload (the type's wire form).
// The receiver checks sequence numbers and counts lost datagrams.
#include <chrono>

#include "skyfix/core/base/log.h"
#include "skyfix/core/msg/packet.h"
#include "skyfix/plugins/io/io_nodes.h"
#include "skyfix/sensors/io/udp.h"

namespace skyfix::io {
namespace {

constexpr char kMagic[4] = {'S', 'K', 'Y', 'F'};
constexpr std::uint8_t kVersion = 1;
enum Kind : std::uint8_t { kData = 0, kEnd = 1 };

std::string header(Kind kind, std::uint32_t seq, const std::string& type, Timestamp t) {
  std::string d(kMagic, 4);
  WireWriter w(d);
  w.put(kVersion);
  w.put(static_cast<std::uint8_t>(kind));
  w.put(seq);
  w.put_string(type);
  w.put(t);
  return d;
}

class UdpSink final : public Node {
 public:
  struct Options {
    std::string host = "127.0.0.1";
    int port = 14600;
    int end_repeats = 3;
    static void declare(Schema<Options>& s) {
      s.param("host", &Options::host).doc("IPv4 address of the receiving udp_source");
      s.param("port", &Options::port).range(1, 65535).doc("UDP port of the receiving udp_source");
      s.param("end_repeats", &Options::end_repeats)
          .range(1, 100)
          .doc("end-of-stream datagrams sent at close (UDP may lose one)");
    }
  };
  static constexpr const char* kType = "udp_sink";
  static void declare(ContractBuilder& c) {
    c.doc("sends every packet to a udp_source in another graph (one datagram per packet)")
        .input_any("in", InputPolicy::kAny, "packets of a type with a wire form (`skyfix describe --messages`)");
  }
  UdpSink(const Options& o, const NodeContext&) : o_(o) {}
  void open() override { socket_.connect(o_.host, o_.port); }
  void process(const InputSet& in, Outputs&) override {
    const Packet& p = in[0];
    if (!p.type()->serialize)
      throw Error("udp_sink cannot send " + p.type_name() + ": that message type has no wire form");
    std::string d = header(kData, seq_++, p.type_name(), p.timestamp());
    p.type()->serialize(p.data(), d);
    socket_.send(d);
  }
  void close(Outputs&) override {
    for (int i = 0; i < o_.end_repeats; ++i) socket_.send(header(kEnd, seq_, "", 0));
  }

 private:
  Options o_;
  UdpSocket socket_;
  std::uint32_t seq_ = 0;
};

class UdpSource final : public Node {
 public:
  struct Options {
    std::string bind = "127.0.0.1";
    int port = 14600;
    std::string message = "AgentState";
    double idle_timeout_s = 10;
    static void declare(Schema<Options>& s) {
      s.param("bind", &Options::bind).doc("IPv4 address to listen on (0.0.0.0: every interface)");
      s.param("port", &Options::port).range(1, 65535).doc("UDP port to listen on");
      s.param("message", &Options::message).doc("the message type expected (packets of another type are refused)");
      s.param("idle_timeout_s", &Options::idle_timeout_s)
          .range(0.01, 86400)
          .unit("s")
          .doc("end the stream when nothing arrives for this long (the sender's end-of-stream ends it sooner)");
    }
    void validate(std::vector<std::string>& problems) const {
      if (!find_message_type(message))
        problems.push_back("message type '" + message + "' is not registered (`skyfix describe --messages`)");
    }
  };
  static constexpr const char* kType = "udp_source";
  static void declare(ContractBuilder& c) {
    c.doc("receives packets sent by a udp_sink in another graph or process")
        .output_typed_by("out", "message", "the packets, with the sender's timestamps");
    c.description("Start the receiving graph first when graphs run in separate processes; in one process "
                  "(`skyfix run receiver.toml sender.toml`) every graph is opened before any runs.");
  }
  UdpSource(const Options& o, const NodeContext& ctx)
      : o_(o), name_(ctx.name), ctx_(ctx), type_(find_message_type(o.message)) {}
  void open() override { socket_.bind(o_.bind, o_.port); }
  bool produce(Outputs& out) override {
    using Clock = std::chrono::steady_clock;
    const auto deadline = Clock::now() + std::chrono::duration<double>(o_.idle_timeout_s);
    while (Clock::now() < deadline && !ctx_.stop_requested()) {
      auto d = socket_.receive(50);
      if (!d) continue;
      if (d->size() < 4 || d->compare(0, 4, kMagic, 4) != 0) {
        SKYFIX_LOG_WARN("{}: ignored a datagram that is not a skyfix packet", name_);
        continue;
      }
      WireReader r(d->data() + 4, d->size() - 4);
      if (r.get<std::uint8_t>() != kVersion) throw Error("udp_source: the sender speaks another link version");
      const auto kind = r.get<std::uint8_t>();
      const auto seq = r.get<std::uint32_t>();
      if (seq > expected_) lost_ += seq - expected_;
      expected_ = seq + 1;
      if (kind == kEnd) return false;
      const std::string type = r.get_string();
      const auto t = r.get<Timestamp>();
      if (type != type_->name)
        throw Error("udp_source '" + name_ + "' expects " + type_->name + " but received " + type +
                    "; set message = \"" + type + "\"");
      const std::size_t offset = d->size() - r.remaining();
      out.emit(0, Packet(t, type_, type_->deserialize(d->data() + offset, r.remaining())));
      return true;
    }
    if (!ctx_.stop_requested())
      SKYFIX_LOG_WARN("{}: nothing received for {} s; ending the stream", name_, o_.idle_timeout_s);
    return false;
  }
  void close(Outputs&) override {
    if (lost_) SKYFIX_LOG_WARN("{}: {} datagrams were lost on the link", name_, lost_);
  }

 private:
  Options o_;
  std::string name_;
  NodeContext ctx_;
  const MessageType* type_;
  UdpSocket socket_;
  std::uint32_t expected_ = 0;
  std::uint64_t lost_ = 0;
};

}  // namespace

NodeType udp_sink_type() { return make_node_type<UdpSink>(); }
NodeType udp_source_type() { return make_node_type<UdpSource>(); }

}  // namespace skyfix::io
