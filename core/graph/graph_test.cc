// Graph validation: every problem of a config in one pass, each located, with did-you-mean.
#include "skyfix/core/graph/graph.h"
#include "skyfix/core/graph/inline_node.h"

#include <gtest/gtest.h>

#include "skyfix/core/config/config.h"
#include "skyfix/core/msg/basic.h"
#include "skyfix/core/msg/image.h"

namespace skyfix {
namespace {

struct TickOptions {
  double rate_hz = 10;
  static void declare(Schema<TickOptions>& s) { s.param("rate_hz", &TickOptions::rate_hz).range(0.1, 1000).doc("rate"); }
};
struct Tick : Node {
  using Options = TickOptions;
  static constexpr const char* kType = "tick";
  static void declare(ContractBuilder& c) { c.doc("source").output<msg::Scalar>("out", "ticks"); }
  Tick(const Options&, const NodeContext&) {}
};
struct Pass : Node {
  using Options = NoOptions;
  static constexpr const char* kType = "pass";
  static void declare(ContractBuilder& c) {
    c.doc("pass").input_any("in", InputPolicy::kAny, "x").output_same_as("out", "in", "x");
  }
  Pass(const Options&, const NodeContext&) {}
};
struct ImageSink : Node {
  using Options = NoOptions;
  static constexpr const char* kType = "image_sink";
  static void declare(ContractBuilder& c) { c.doc("sink").input<msg::Image>("image", InputPolicy::kAny, "frames"); }
  ImageSink(const Options&, const NodeContext&) {}
};
struct Sampler : Node {
  using Options = NoOptions;
  static constexpr const char* kType = "sampler";
  static void declare(ContractBuilder& c) {
    c.doc("sampler")
        .input_any("trigger", InputPolicy::kAny, "when")
        .input_any("signal", InputPolicy::kInterpolate, "what")
        .output_same_as("out", "signal", "x");
  }
  Sampler(const Options&, const NodeContext&) {}
};

NodeRegistry& registry() {
  static NodeRegistry r = [] {
    NodeRegistry reg;
    reg.add(make_node_type<Tick>(), "test");
    reg.add(make_node_type<Pass>(), "test");
    reg.add(make_node_type<ImageSink>(), "test");
    reg.add(make_node_type<Sampler>(), "test");
    return reg;
  }();
  return r;
}

std::unique_ptr<Graph> build(const std::string& text, Diagnostics& d) {
  auto spec = parse_config(text, "g.toml", ".", d);
  return Graph::build(spec, registry(), d);
}

bool has(const Diagnostics& d, int line, const std::string& needle) {
  for (const auto& i : d.items())
    if (i.where.line == line && i.message.find(needle) != std::string::npos && i.where.column > 0) return true;
  return false;
}

}  // namespace

TEST(GraphValidation, ReportsAllEightKindsOfErrorInOnePass) {
  Diagnostics d;
  auto g = build(R"([[node]]
name = "a"
type = "tik"

[[node]]
name = "b"
type = "tick"
rate_hx = 3

[[node]]
name = "c"
type = "tick"
rate_hz = "fast"

[[node]]
name = "e"
type = "tick"
rate_hz = 5000

[[node]]
name = "f"
type = "image_sink"
inputs = { image = "e.out" }

[[node]]
name = "g"
type = "sampler"
inputs = { signal = "e.out" }

[[node]]
name = "h"
type = "pass"
inputs = { in = "i.out" }

[[node]]
name = "i"
type = "pass"
inputs = { in = "h.out" }

[[node]]
name = "b"
type = "pass"
)",
                 d);
  EXPECT_EQ(g, nullptr);
  EXPECT_EQ(d.error_count(), 8) << d.str();
  EXPECT_TRUE(has(d, 3, "unknown node type 'tik'; did you mean 'tick'?")) << d.str();
  EXPECT_TRUE(has(d, 8, "unknown parameter 'rate_hx'") && has(d, 8, "did you mean 'rate_hz'?")) << d.str();
  EXPECT_TRUE(has(d, 13, "expects double, got a string")) << d.str();
  EXPECT_TRUE(has(d, 18, "value 5000 is out of range [0.1, 1000]")) << d.str();
  EXPECT_TRUE(has(d, 23, "port type mismatch: input 'image' of node 'f' (image_sink) expects Image, but output 'out' "
                         "of node 'e' (tick) produces Scalar"))
      << d.str();
  EXPECT_TRUE(has(d, 26, "required input 'trigger' of node 'g' (sampler) is not connected")) << d.str();
  EXPECT_TRUE(has(d, 31, "cycle: ") || has(d, 36, "cycle: ")) << d.str();
  EXPECT_TRUE(has(d, 41, "duplicate node name 'b' (first declared at g.toml:6:8)")) << d.str();
}

TEST(GraphValidation, UnknownPortsAndNodesGetSuggestions) {
  Diagnostics d;
  build(R"([[node]]
name = "tick1"
type = "tick"
[[node]]
name = "p"
type = "pass"
inputs = { inn = "tick1.out" }
[[node]]
name = "q"
type = "pass"
inputs = { in = "tick2.out" }
[[node]]
name = "r"
type = "pass"
inputs = { in = "tick1.uot" }
)",
        d);
  EXPECT_TRUE(has(d, 7, "has no input port 'inn'; did you mean 'in'?")) << d.str();
  EXPECT_TRUE(has(d, 11, "names unknown node 'tick2'; did you mean 'tick1'?")) << d.str();
  EXPECT_TRUE(has(d, 15, "has no output port 'uot'; did you mean 'out'?")) << d.str();
}

TEST(GraphValidation, SameAsOutputsCarryTheirInputsTypeDownstream) {
  Diagnostics d;
  build(R"([[node]]
name = "t"
type = "tick"
[[node]]
name = "p"
type = "pass"
inputs = { in = "t" }
[[node]]
name = "s"
type = "image_sink"
inputs = { image = "p.out" }
)",
        d);
  EXPECT_EQ(d.error_count(), 1) << d.str();
  EXPECT_TRUE(has(d, 11, "expects Image, but output 'out' of node 'p' (pass) produces Scalar")) << d.str();
}

TEST(GraphValidation, ValidGraphHasTopologicalOrderAndDot) {
  Diagnostics d;
  auto g = build(R"([[node]]
name = "sink"
type = "pass"
inputs = { in = "src.out" }
[[node]]
name = "src"
type = "tick"
)",
                 d);
  ASSERT_NE(g, nullptr) << d.str();
  EXPECT_EQ(g->topological_order(), (std::vector<int>{1, 0}));
  const std::string dot = g->to_dot();
  EXPECT_NE(dot.find("\"src\" -> \"sink\""), std::string::npos) << dot;
  EXPECT_NE(dot.find("Scalar"), std::string::npos) << dot;
}

TEST(GraphValidation, ExecutorOptionsAreCheckedToo) {
  Diagnostics d;
  build("[executor]\ntype = \"realtim\"\nthreads = 0\n", d);
  EXPECT_TRUE(has(d, 2, "did you mean 'realtime'?")) << d.str();
  EXPECT_TRUE(has(d, 3, "out of range")) << d.str();
}

}  // namespace skyfix

// Stages: a node type with parameters on one line, run in-process (inline_node.h).
namespace skyfix {
namespace {
struct Gain : Node {
  struct Options {
    double k = 2, offset = 0;
    static void declare(Schema<Options>& s) {
      s.param("k", &Options::k).range(-10, 10).doc("gain");
      s.param("offset", &Options::offset).interchangeable().doc("offset");
    }
  };
  static constexpr const char* kType = "gain";
  static void declare(ContractBuilder& c) {
    c.doc("gain").input<msg::Scalar>("in", InputPolicy::kAny, "x").output<msg::Scalar>("out", "k x + offset");
  }
  Gain(const Options& o, const NodeContext&) : o_(o) {}
  void process(const InputSet& in, Outputs& out) override {
    out.emit(0, Packet::make(in.timestamp(), msg::Scalar{o_.k * in.get<msg::Scalar>(0).value + o_.offset}));
  }
  Options o_;
};
const NodeRegistry& stage_registry() {
  static NodeRegistry r = [] {
    NodeRegistry reg(&registry());
    reg.add(make_node_type<Gain>(), "test");
    return reg;
  }();
  return r;
}
}  // namespace

TEST(Stage, ParsesTypeAndTomlValuesAndPrintsThemSorted) {
  const StageSpec s = StageSpec::parse("sift  rootsift=true n_features=1000 name=\"a b\" list=[1, 2] mode=fast");
  EXPECT_EQ(s.type, "sift");
  EXPECT_EQ(std::get<bool>(s.params.at("rootsift").value), true);
  EXPECT_EQ(std::get<std::int64_t>(s.params.at("n_features").value), 1000);
  EXPECT_EQ(std::get<std::string>(s.params.at("name").value), "a b");
  EXPECT_EQ(std::get<std::vector<std::int64_t>>(s.params.at("list").value), (std::vector<std::int64_t>{1, 2}));
  EXPECT_EQ(std::get<std::string>(s.params.at("mode").value), "fast");  // not TOML: a bare string
  EXPECT_EQ(s.str(), "sift list=[1, 2] mode=\"fast\" n_features=1000 name=\"a b\" rootsift=true");
  EXPECT_EQ(StageSpec::parse(s.str()).str(), s.str());
  EXPECT_THROW(StageSpec::parse(""), ConfigError);
  EXPECT_THROW(StageSpec::parse("n_features=3"), ConfigError);
  try {
    StageSpec::parse("sift n_features");
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_NE(e.diagnostics().str().find("'n_features' is not key=value"), std::string::npos) << e.diagnostics().str();
  }
}

TEST(Stage, InlineNodeRunsATypeFromTheRegistryAndChecksItLikeAConfigNode) {
  InlineNode n(stage_registry(), StageSpec::parse("gain k=3 offset=1"));
  auto out = n.process(5, {Packet::make(5, msg::Scalar{2})});
  ASSERT_EQ(out.size(), 1u);
  ASSERT_EQ(out[0].size(), 1u);
  EXPECT_EQ(out[0][0].timestamp(), 5);
  EXPECT_EQ(out[0][0].get<msg::Scalar>().value, 7);
  // Every parameter with its value or default; the interchangeable ones left out on request.
  EXPECT_EQ(resolved_params(n.contract(), n.stage().params), "k=3.0 offset=1.0");
  EXPECT_EQ(resolved_params(n.contract(), StageSpec::parse("gain").params), "k=2.0 offset=0.0");
  EXPECT_EQ(resolved_params(n.contract(), n.stage().params, true), "k=3.0");
  auto fails = [](const std::string& text, const std::string& needle) {
    try {
      InlineNode bad(stage_registry(), StageSpec::parse(text));
      ADD_FAILURE() << text;
    } catch (const ConfigError& e) {
      EXPECT_NE(e.diagnostics().str().find(needle), std::string::npos) << e.diagnostics().str();
    }
  };
  fails("gian", "<stage>: error: unknown node type 'gian'; did you mean 'gain'?");
  fails("gain kk=1", "unknown parameter 'kk'");
  fails("gain k=100", "parameter 'k'");
  EXPECT_THROW(n.process(6, {}), Error);  // one packet per input port
}

}  // namespace skyfix
