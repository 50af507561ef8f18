// Flow helpers: passthrough, tee (passthrough that logs), decimate (one packet in N),
// drop_windows (an outage) and resample (a signal at a trigger's timestamps). Fan-out needs no node: any output may feed many inputs.
#include <optional>

#include "skyfix/core/base/log.h"
#include "skyfix/plugins/io/io_nodes.h"

namespace skyfix::io {
namespace {

class Passthrough final : public Node {
 public:
  using Options = NoOptions;
  static constexpr const char* kType = "passthrough";
  static void declare(ContractBuilder& c) {
    c.doc("forwards every packet unchanged (tests, benchmarks, graph structure)")
        .input_any("in", InputPolicy::kAny, "anything")
        .output_same_as("out", "in", "the same packets");
  }
  Passthrough(const Options&, const NodeContext&) {}
  void process(const InputSet& in, Outputs& out) override { out.emit(0, in[0]); }
};

class Tee final : public Node {
 public:
  struct Options {
    std::string level = "info";
    int every = 1;
    static void declare(Schema<Options>& s) {
      s.param("level", &Options::level).choices({"trace", "debug", "info", "warn"}).doc("log level of the lines");
      s.param("every", &Options::every).min(1).doc("log one packet in N");
    }
  };
  static constexpr const char* kType = "tee";
  static void declare(ContractBuilder& c) {
    c.doc("forwards every packet and logs one line per packet (type, timestamp) for debugging")
        .input_any("in", InputPolicy::kAny, "anything")
        .output_same_as("out", "in", "the same packets");
  }
  Tee(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name), level_(spdlog::level::from_str(o.level)) {}
  void process(const InputSet& in, Outputs& out) override {
    if (n_++ % static_cast<std::uint64_t>(o_.every) == 0)
      logger().log(level_, "{}: {} at t={} ns", name_, in[0].type_name(), in[0].timestamp());
    out.emit(0, in[0]);
  }

 private:
  Options o_;
  std::string name_;
  spdlog::level::level_enum level_;
  std::uint64_t n_ = 0;
};

class Decimate final : public Node {
 public:
  struct Options {
    int every = 10;
    int offset = 0;
    static void declare(Schema<Options>& s) {
      s.param("every", &Options::every).range(1, 1000000).doc("forward one packet in N");
      s.param("offset", &Options::offset).min(0).doc("index of the first forwarded packet (0: the first)");
    }
  };
  static constexpr const char* kType = "decimate";
  static void declare(ContractBuilder& c) {
    c.doc("forwards one packet in N (e.g. visual GPS at 1 Hz from a 10 Hz camera)")
        .input_any("in", InputPolicy::kAny, "anything")
        .output_same_as("out", "in", "packets offset, offset + every, offset + 2 every, ...");
  }
  Decimate(const Options& o, const NodeContext&) : o_(o) {}
  void process(const InputSet& in, Outputs& out) override {
    const std::int64_t k = n_++ - o_.offset;
    if (k >= 0 && k % o_.every == 0) out.emit(0, in[0]);
  }

 private:
  Options o_;
  std::int64_t n_ = 0;
};

class DropWindows final : public Node {
 public:
  struct Options {
    std::vector<double> windows;
    static void declare(Schema<Options>& s) {
      s.param("windows", &Options::windows)
          .unit("s")
          .doc("start, end pairs, in seconds after the first packet: packets inside are dropped (an outage)");
    }
    void validate(std::vector<std::string>& problems) const {
      if (windows.size() % 2) problems.push_back("windows takes start, end pairs");
    }
  };
  static constexpr const char* kType = "drop_windows";
  static void declare(ContractBuilder& c) {
    c.doc("drops packets inside time windows (an outage on real data: GNSS lost for a while)")
        .input_any("in", InputPolicy::kAny, "anything")
        .output_same_as("out", "in", "the packets outside every window");
  }
  DropWindows(const Options& o, const NodeContext&) : o_(o) {}
  void process(const InputSet& in, Outputs& out) override {
    if (!t0_) t0_ = in.timestamp();
    const double t = (in.timestamp() - *t0_) * 1e-9;
    for (std::size_t w = 0; w + 1 < o_.windows.size(); w += 2)
      if (t >= o_.windows[w] && t < o_.windows[w + 1]) return;
    out.emit(0, in[0]);
  }

 private:
  Options o_;
  std::optional<Timestamp> t0_;
};

class Resample final : public Node {
 public:
  using Options = NoOptions;
  static constexpr const char* kType = "resample";
  static void declare(ContractBuilder& c) {
    c.doc("evaluates a continuous signal at the timestamps of a trigger stream (e.g. GNSS at camera exposures)")
        .input_any("trigger", InputPolicy::kAny, "its timestamps are where the signal is evaluated")
        .input_any("signal", InputPolicy::kInterpolate, "an interpolable stream (Scalar, GnssFix, Attitude, ...)")
        .output_same_as("out", "signal", "the signal at each trigger time; none before the signal starts or after it ends");
  }
  Resample(const Options&, const NodeContext&) {}
  void process(const InputSet& in, Outputs& out) override {
    if (in.has(1)) out.emit(0, in[1].at(in.timestamp()));
  }
};

}  // namespace

NodeType passthrough_type() { return make_node_type<Passthrough>(); }
NodeType tee_type() { return make_node_type<Tee>(); }
NodeType resample_type() { return make_node_type<Resample>(); }
NodeType decimate_type() { return make_node_type<Decimate>(); }
NodeType drop_windows_type() { return make_node_type<DropWindows>(); }

}  // namespace skyfix::io
