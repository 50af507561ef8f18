// signal_source: a synthetic test signal at a fixed rate (as GStreamer's audiotestsrc).
#include <cmath>

#include "skyfix/core/msg/basic.h"
#include "skyfix/plugins/io/io_nodes.h"

namespace skyfix::io {
namespace {

class SignalSource final : public Node {
 public:
  struct Options {
    double rate_hz = 100;
    double duration_s = 10;
    double start_s = 0;
    std::string waveform = "sine";
    double amplitude = 1;
    double frequency_hz = 1;
    double offset = 0;

    static void declare(Schema<Options>& s) {
      s.param("rate_hz", &Options::rate_hz).range(1e-3, 1e7).unit("Hz").doc("samples per second");
      s.param("duration_s", &Options::duration_s).min(0).unit("s").doc("length of the signal; samples at t < start_s + duration_s");
      s.param("start_s", &Options::start_s).unit("s").doc("time of the first sample");
      s.param("waveform", &Options::waveform)
          .choices({"sine", "ramp", "square", "constant"})
          .doc("sine: offset + amplitude*sin(2*pi*f*t); ramp: offset + amplitude*t; square: sign of the sine; "
               "constant: offset");
      s.param("amplitude", &Options::amplitude).doc("peak value (ramp: slope per second)");
      s.param("frequency_hz", &Options::frequency_hz).min(0).unit("Hz").doc("frequency of sine and square");
      s.param("offset", &Options::offset).doc("added to every sample");
    }
  };
  static constexpr const char* kType = "signal_source";
  static void declare(ContractBuilder& c) {
    c.doc("emits a synthetic scalar signal at a fixed rate (tests, demos, benchmarks)")
        .output<msg::Scalar>("out", "one sample every 1/rate_hz seconds, t = start_s + k/rate_hz");
  }

  SignalSource(const Options& o, const NodeContext&) : o_(o) {
    const double n = std::ceil(o.duration_s * o.rate_hz - 1e-9);
    count_ = n > 0 ? static_cast<std::int64_t>(n) : 0;
  }

  bool produce(Outputs& out) override {
    if (k_ >= count_) return false;
    const Timestamp t = seconds_to_ns(o_.start_s) + static_cast<Timestamp>(std::llround(double(k_) * 1e9 / o_.rate_hz));
    const double ts = ns_to_seconds(t);
    double v = o_.offset;
    const double phase = 2 * M_PI * o_.frequency_hz * ts;
    if (o_.waveform == "sine") v += o_.amplitude * std::sin(phase);
    else if (o_.waveform == "ramp") v += o_.amplitude * ts;
    else if (o_.waveform == "square") v += o_.amplitude * (std::sin(phase) >= 0 ? 1 : -1);
    out.emit("out", t, msg::Scalar{v});
    return ++k_ < count_;
  }

 private:
  Options o_;
  std::int64_t count_ = 0, k_ = 0;
};

}  // namespace

NodeType signal_source_type() { return make_node_type<SignalSource>(); }

}  // namespace skyfix::io
