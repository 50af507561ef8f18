// The TOML config loader and the graph validator: any text gives diagnostics, never a crash.
// Node types of every parameter type and input policy stand in for the plugins.
#include "fuzz.h"
#include "skyfix/core/config/config.h"
#include "skyfix/core/graph/graph.h"
#include "skyfix/core/graph/node_type.h"
#include "skyfix/core/msg/basic.h"

namespace skyfix::fuzz {
namespace {

struct SourceOptions {
  double rate_hz = 10;
  int count = 3;
  bool flag = false;
  std::string mode = "a";
  std::filesystem::path path;
  std::vector<double> weights;
  std::vector<int> ids;
  std::vector<std::string> names;
  static void declare(Schema<SourceOptions>& s) {
    s.param("rate_hz", &SourceOptions::rate_hz).range(0.1, 100).doc("rate");
    s.param("count", &SourceOptions::count).min(0).doc("count");
    s.param("flag", &SourceOptions::flag).doc("flag");
    s.param("mode", &SourceOptions::mode).choices({"a", "b"}).doc("mode");
    s.param("path", &SourceOptions::path).reads_file().doc("path");
    s.param("weights", &SourceOptions::weights).doc("weights");
    s.param("ids", &SourceOptions::ids).doc("ids");
    s.param("names", &SourceOptions::names).doc("names");
  }
  void validate(std::vector<std::string>& problems) const {
    if (count > 100 && flag) problems.push_back("count > 100 with flag");
  }
};
class Source final : public Node {
 public:
  using Options = SourceOptions;
  static constexpr const char* kType = "src";
  static void declare(ContractBuilder& c) {
    c.doc("source").output<msg::Scalar>("out", "scalars").output<msg::Vector>("vec", "vectors");
  }
  Source(const Options&, const NodeContext&) {}
};
class Join final : public Node {
 public:
  using Options = NoOptions;
  static constexpr const char* kType = "join";
  static void declare(ContractBuilder& c) {
    c.doc("join")
        .input<msg::Scalar>("a", InputPolicy::kSync, "a")
        .input<msg::Scalar>("b", InputPolicy::kSync, "b", true)
        .input<msg::Scalar>("late", InputPolicy::kLatest, "latest", true)
        .input<msg::Scalar>("interp", InputPolicy::kInterpolate, "interpolated", true)
        .input<msg::Scalar>("fb", InputPolicy::kFeedback, "feedback", true)
        .output<msg::Scalar>("out", "out");
  }
  Join(const Options&, const NodeContext&) {}
};
class Sink final : public Node {
 public:
  using Options = NoOptions;
  static constexpr const char* kType = "sink";
  static void declare(ContractBuilder& c) { c.doc("sink").input_any("in", InputPolicy::kAny, "anything"); }
  Sink(const Options&, const NodeContext&) {}
};

const NodeRegistry& registry() {
  static NodeRegistry r = [] {
    NodeRegistry reg;
    reg.add(make_node_type<Source>(), "fuzz");
    reg.add(make_node_type<Join>(), "fuzz");
    reg.add(make_node_type<Sink>(), "fuzz");
    return reg;
  }();
  return r;
}

}  // namespace
}  // namespace skyfix::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace skyfix;
  const std::string s = fuzz::text(data, size);
  Diagnostics d;
  GraphSpec spec = parse_config(s, "fuzz.toml", "/nonexistent", d);
  // The first line, read as --set overrides, as a command line would give them.
  apply_overrides(spec, {s.substr(0, s.find('\n'))}, d);
  auto graph = Graph::build(spec, fuzz::registry(), d);
  FUZZ_CHECK(graph != nullptr || d.has_errors(), "an invalid graph without a diagnostic");
  if (graph) (void)graph->to_dot();
  (void)d.str();
  return 0;
}
