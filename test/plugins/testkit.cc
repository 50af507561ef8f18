// A plugin library for the engine's own tests: nodes that expose exactly what the engine
// delivered, so tests can assert input policies, bounds and failure handling.
#include <chrono>
#include <cmath>
#include <thread>

#include "skyfix/core/msg/basic.h"
#include "skyfix/core/msg/image.h"
#include "skyfix/core/plugin/plugin_abi.h"

namespace skyfix::testkit {
namespace {

double value_or_nan(const InputSet& in, std::size_t port) {
  return in.has(port) ? in[port].get<msg::Scalar>().value : std::nan("");
}

// Emits [t_s, trigger, interp, latest] for every trigger packet; NaN for an empty slot.
class Probe final : public Node {
 public:
  using Options = NoOptions;
  static constexpr const char* kType = "probe";
  static void declare(ContractBuilder& c) {
    c.doc("test: reports what the engine delivered on each policy")
        .input<msg::Scalar>("trigger", InputPolicy::kAny, "runs once per packet")
        .input<msg::Scalar>("interp", InputPolicy::kInterpolate, "interpolated at the trigger time", true)
        .input<msg::Scalar>("latest", InputPolicy::kLatest, "newest at or before the trigger time", true)
        .output<msg::Vector>("out", "[t_s, trigger, interp, latest]");
  }
  Probe(const Options&, const NodeContext&) {}
  void process(const InputSet& in, Outputs& out) override {
    out.emit("out", in.timestamp(),
             msg::Vector{{ns_to_seconds(in.timestamp()), value_or_nan(in, 0), value_or_nan(in, 1), value_or_nan(in, 2)}});
  }
};

class SyncPair final : public Node {
 public:
  using Options = NoOptions;
  static constexpr const char* kType = "sync_pair";
  static void declare(ContractBuilder& c) {
    c.doc("test: joins two sync inputs")
        .input<msg::Scalar>("a", InputPolicy::kSync, "first")
        .input<msg::Scalar>("b", InputPolicy::kSync, "second")
        .output<msg::Vector>("out", "[a, b] at each common timestamp");
  }
  SyncPair(const Options&, const NodeContext&) {}
  void process(const InputSet& in, Outputs& out) override {
    out.emit("out", in.timestamp(), msg::Vector{{value_or_nan(in, 0), value_or_nan(in, 1)}});
  }
};

class ImageSink final : public Node {
 public:
  using Options = NoOptions;
  static constexpr const char* kType = "image_sink";
  static void declare(ContractBuilder& c) {
    c.doc("test: a sink with a typed (Image) input").input<msg::Image>("image", InputPolicy::kAny, "frames");
  }
  ImageSink(const Options&, const NodeContext&) {}
};

class DropAll final : public Node {
 public:
  using Options = NoOptions;
  static constexpr const char* kType = "drop_all";
  static void declare(ContractBuilder& c) {
    c.doc("test: consumes everything and never emits (a silent node)")
        .input<msg::Scalar>("in", InputPolicy::kAny, "anything")
        .output<msg::Scalar>("out", "never written");
  }
  DropAll(const Options&, const NodeContext&) {}
};

class Slow final : public Node {
 public:
  struct Options {
    double delay_ms = 1;
    int fail_after = -1;
    static void declare(Schema<Options>& s) {
      s.param("delay_ms", &Options::delay_ms).min(0).unit("ms").doc("sleep per packet");
      s.param("fail_after", &Options::fail_after).min(-1).doc("throw on packet N (-1: never)");
    }
  };
  static constexpr const char* kType = "slow";
  static void declare(ContractBuilder& c) {
    c.doc("test: a passthrough that sleeps per packet, and can fail")
        .input<msg::Scalar>("in", InputPolicy::kAny, "anything")
        .output<msg::Scalar>("out", "the same packets");
  }
  Slow(const Options& o, const NodeContext&) : o_(o) {}
  void process(const InputSet& in, Outputs& out) override {
    if (o_.fail_after >= 0 && n_++ == o_.fail_after) throw Error("failing on purpose at packet " + std::to_string(o_.fail_after));
    std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(o_.delay_ms));
    out.emit(0, in[0]);
  }

 private:
  Options o_;
  int n_ = 0;
};

// Takes anything; throws on packet N: a node that fails mid-run, for the sinks' tests.
class FailAt final : public Node {
 public:
  struct Options {
    int packet = 0;
    static void declare(Schema<Options>& s) { s.param("packet", &Options::packet).min(0).doc("throw on this packet (0-based)"); }
  };
  static constexpr const char* kType = "fail_at";
  static void declare(ContractBuilder& c) {
    c.doc("test: takes packets of any type and throws on packet N").input_any("in", InputPolicy::kAny, "anything");
  }
  FailAt(const Options& o, const NodeContext&) : o_(o) {}
  void process(const InputSet&, Outputs&) override {
    if (n_++ == o_.packet) throw Error("failing on purpose at packet " + std::to_string(o_.packet));
  }

 private:
  Options o_;
  int n_ = 0;
};

}  // namespace
}  // namespace skyfix::testkit

SKYFIX_PLUGIN(testkit, "0.0.1", "MIT", "nodes for the engine's own tests",
              skyfix::make_node_type<skyfix::testkit::Probe>(), skyfix::make_node_type<skyfix::testkit::SyncPair>(),
              skyfix::make_node_type<skyfix::testkit::ImageSink>(), skyfix::make_node_type<skyfix::testkit::DropAll>(),
              skyfix::make_node_type<skyfix::testkit::Slow>(), skyfix::make_node_type<skyfix::testkit::FailAt>())
