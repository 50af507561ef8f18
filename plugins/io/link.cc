// Links between graphs: udp_sink sends packets, udp_source receives them. Several graphs —
// in one process (`skyfix run a.toml b.toml`) or on several vehicles — become one system.
//
// One datagram per packet (the layout: sensors/io/link_datagram.h), with a key the signature
// trailer (sensors/io/link_auth.h). Which datagrams a receiver takes, and the sender's fault
// injection, are sensors/io/link_receiver.h; these nodes add the sockets, the log and the
// bad-input counters.
#include <chrono>
#include <optional>

#include "skyfix/core/base/log.h"
#include "skyfix/core/msg/packet.h"
#include "skyfix/plugins/io/io_nodes.h"
#include "skyfix/sensors/io/link_receiver.h"
#include "skyfix/sensors/io/udp.h"

namespace skyfix::io {
namespace {

class UdpSink final : public Node {
 public:
  struct Options {
    std::string host = "127.0.0.1";
    int port = 14600;
    int end_repeats = 3;
    std::filesystem::path key_file;
    std::vector<int> also_ports;
    double loss = 0;
    std::vector<double> outages;
    int seed = 1;
    static void declare(Schema<Options>& s) {
      s.param("host", &Options::host).doc("IPv4 address of the receiving udp_source");
      s.param("port", &Options::port).range(1, 65535).doc("UDP port of the receiving udp_source");
      s.param("also_ports", &Options::also_ports)
          .doc("more receivers on the same host, one port each (a leader's state to every follower)");
      s.param("loss", &Options::loss)
          .range(0, 1)
          .doc("fault injection (tests, trials): the fraction of datagrams not sent, drawn at random (seed)");
      s.param("outages", &Options::outages)
          .doc("fault injection: start_s, end_s pairs, seconds after the first packet's timestamp, in which "
               "nothing is sent (a link outage)");
      s.param("seed", &Options::seed).min(0).doc("seed of the loss draws");
      s.param("end_repeats", &Options::end_repeats)
          .range(1, 100)
          .doc("end-of-stream datagrams sent at close (UDP may lose one)");
      s.param("key_file", &Options::key_file).reads_file()
          .doc("shared link key (>= 16 bytes; the receivers' key_file): every datagram is signed with HMAC-SHA256, "
               "a sequence number and the send time (docs/swarm.md); empty: unsigned");
    }
    void validate(std::vector<std::string>& problems) const {
      if (outages.size() % 2 != 0) problems.push_back("outages takes start_s, end_s pairs");
      for (int p : also_ports)
        if (p < 1 || p > 65535) problems.push_back("also_ports: " + std::to_string(p) + " is not a UDP port");
    }
  };
  static constexpr const char* kType = "udp_sink";
  static void declare(ContractBuilder& c) {
    c.doc("sends every packet to a udp_source in another graph (one datagram per packet)")
        .input_any("in", InputPolicy::kAny, "packets of a type with a wire form (`skyfix describe --messages`)");
  }
  UdpSink(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name), faults_(o.loss, o.outages, o.seed) {
    if (!o.key_file.empty()) signer_.emplace(LinkKey::read(o.key_file));
  }
  void open() override {
    std::vector<int> ports{o_.port};
    ports.insert(ports.end(), o_.also_ports.begin(), o_.also_ports.end());
    for (int port : ports) {
      sockets_.push_back(std::make_unique<UdpSocket>());
      sockets_.back()->connect(o_.host, port);
    }
  }
  void process(const InputSet& in, Outputs&) override {
    const Packet& p = in[0];
    if (!p.type()->serialize)
      throw Error("udp_sink cannot send " + p.type_name() + ": that message type has no wire form");
    std::string d = encode_link_header(signer_.has_value(), LinkKind::kData, seq_++, p.type_name(), p.timestamp());
    p.type()->serialize(p.data(), d);
    const LinkFaults::Verdict f = faults_.next(p.timestamp());
    if (f.outage_started >= 0)
      SKYFIX_LOG_WARN("{}: injected link outage from {} s to {} s", name_, o_.outages[2 * f.outage_started],
                      o_.outages[2 * f.outage_started + 1]);
    if (f.drop) return;
    send(d);
  }
  void close(Outputs&) override {
    for (int i = 0; i < o_.end_repeats; ++i) {
      std::string d = encode_link_header(signer_.has_value(), LinkKind::kEnd, seq_, "", 0);
      send(d);
    }
  }

 private:
  void send(std::string& d) {
    if (signer_) signer_->sign(d, utc_now_ns());
    for (auto& s : sockets_) s->send(d);
  }
  Options o_;
  std::string name_;
  std::vector<std::unique_ptr<UdpSocket>> sockets_;
  std::optional<LinkSigner> signer_;
  std::uint32_t seq_ = 0;
  LinkFaults faults_;
};

class UdpSource final : public Node {
 public:
  struct Options {
    std::string bind = "127.0.0.1";
    int port = 14600;
    std::string message = "AgentState";
    double idle_timeout_s = 10;
    std::filesystem::path key_file;
    double window_s = 5;
    double max_delay_s = 0;
    static void declare(Schema<Options>& s) {
      s.param("bind", &Options::bind).doc("IPv4 address to listen on (0.0.0.0: every interface)");
      s.param("port", &Options::port).range(1, 65535).doc("UDP port to listen on");
      s.param("message", &Options::message).doc("the message type expected (packets of another type are dropped)");
      s.param("idle_timeout_s", &Options::idle_timeout_s)
          .range(0.01, 86400)
          .unit("s")
          .doc("end the stream when nothing arrives for this long (the sender's end-of-stream ends it sooner)");
      s.param("key_file", &Options::key_file).reads_file()
          .doc("shared link key (the senders' key_file): only datagrams with a valid HMAC-SHA256, a new sequence "
               "number and a send time within window_s are accepted; others are dropped and counted. Empty: "
               "unsigned datagrams are accepted");
      s.param("window_s", &Options::window_s)
          .range(0.01, 3600)
          .unit("s")
          .doc("a signed datagram sent further than this from the receiver's clock is dropped as stale (an old "
               "one replayed); the vehicles' clocks must agree within it");
      s.param("max_delay_s", &Options::max_delay_s)
          .range(0, 3600)
          .unit("s")
          .doc("a live link (the senders' timestamps are UTC, [executor] clock = \"utc\"): while nothing arrives, "
               "promise that no packet stamped more than this before the system clock will come, so consumers "
               "go on without it (a follower holds on a silent leader); a later, older packet is dropped and "
               "counted. 0: no promise (a consumer waits for the link)");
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
                  "(`skyfix run receiver.toml sender.toml`) every graph is opened before any runs. A datagram "
                  "that cannot be trusted or read (forged, replayed, stale, malformed) is never acted on: it is bad "
                  "input, counted under its reason (--stats) with the first few logged, or the end of the run "
                  "with on_bad_input = \"fail\".");
  }
  UdpSource(const Options& o, const NodeContext& ctx)
      : o_(o), name_(ctx.name), ctx_(ctx), type_(find_message_type(o.message)), receiver_(type_->name, verifier(o)) {}
  void open() override { socket_.bind(o_.bind, o_.port); }
  bool produce(Outputs& out) override {
    using Clock = std::chrono::steady_clock;
    if (last_rx_ == Clock::time_point{}) last_rx_ = Clock::now();
    const auto deadline = last_rx_ + std::chrono::duration<double>(o_.idle_timeout_s);
    while (Clock::now() < deadline && !ctx_.stop_requested()) {
      auto d = socket_.receive(50);
      if (!d) {
        if (o_.max_delay_s > 0) {
          out.promise(utc_now_ns() - seconds_to_ns(o_.max_delay_s));
          return true;
        }
        continue;
      }
      last_rx_ = Clock::now();
      try {
        switch (accept(*d, out)) {
          case Accept::kPacket: return true;
          case Accept::kEnd: return false;
          case Accept::kDropped: continue;
        }
      } catch (const Error& e) {  // a truncated or garbled body
        drop("malformed", e.what());
      }
    }
    if (!ctx_.stop_requested())
      SKYFIX_LOG_WARN("{}: nothing received for {} s; ending the stream", name_, o_.idle_timeout_s);
    return false;
  }
  void close(Outputs&) override {
    if (receiver_.lost()) SKYFIX_LOG_WARN("{}: {} datagrams were lost on the link", name_, receiver_.lost());
  }

 private:
  enum class Accept { kPacket, kEnd, kDropped };

  // A datagram that cannot be trusted or read: never acted on; bad input under the node's policy.
  void drop(const std::string& why, const std::string& detail) { ctx_.bad_input->report(why + " datagram", detail); }

  static std::optional<LinkVerifier> verifier(const Options& o) {
    if (o.key_file.empty()) return std::nullopt;
    return LinkVerifier(LinkKey::read(o.key_file), o.window_s);
  }

  // The rules are LinkReceiver's (sensors/io/link_receiver.h); this emits, drops or ends.
  Accept accept(std::string& d, Outputs& out) {
    const LinkReceipt r = receiver_.accept(d, utc_now_ns());
    if (r.unverified && !warned_unverified_) {
      SKYFIX_LOG_WARN("{}: the sender signs its datagrams but this udp_source has no key_file: not verified", name_);
      warned_unverified_ = true;
    }
    switch (r.kind) {
      case LinkReceipt::kEnd: return Accept::kEnd;
      case LinkReceipt::kDropped: drop(r.reason, r.detail); return Accept::kDropped;
      case LinkReceipt::kData: break;
    }
    out.emit(0, Packet(r.body.t, type_,
                       type_->deserialize(d.data() + r.body.payload_offset, d.size() - r.body.payload_offset)));
    return Accept::kPacket;
  }

  Options o_;
  std::string name_;
  NodeContext ctx_;
  const MessageType* type_;
  UdpSocket socket_;
  LinkReceiver receiver_;
  bool warned_unverified_ = false;
  std::chrono::steady_clock::time_point last_rx_{};
};

}  // namespace

NodeType udp_sink_type() { return make_node_type<UdpSink>(); }
NodeType udp_source_type() { return make_node_type<UdpSource>(); }

}  // namespace skyfix::io
