// Feedback edges: a loop is valid only when a declared back edge into a feedback port closes
// it; each packet on it reaches the node before its next step; replay stays deterministic.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "skyfix/core/config/config.h"
#include "skyfix/core/graph/executor.h"
#include "skyfix/core/graph/graph.h"
#include "skyfix/core/msg/basic.h"

namespace skyfix {
namespace {

std::atomic<int> g_processed{0};  // Consumer's process() calls

// A plant: x_{k+1} = x_k + u, where u is the last command that came back on `command`.
struct Plant : Node {
  struct Options {
    int steps = 20;
    double x0 = 10;
    static void declare(Schema<Options>& s) {
      s.param("steps", &Options::steps).range(1, 100000).doc("steps");
      s.param("x0", &Options::x0).doc("initial state");
    }
  };
  static constexpr const char* kType = "plant";
  static void declare(ContractBuilder& c) {
    c.doc("a first-order plant")
        .input<msg::Scalar>("command", InputPolicy::kFeedback, "u", true)
        .output<msg::Scalar>("state", "x");
  }
  Plant(const Options& o, const NodeContext&) : o_(o), x_(o.x0) {}
  bool produce(Outputs& out) override {
    if (k_ > 0) x_ += u_;
    out.emit("state", Timestamp(k_) * 10'000'000, msg::Scalar{x_});
    u_ = 0;  // a command acts for one step
    if (k_ + 1 == o_.steps) consumed_at_end = g_processed.load();
    return ++k_ < o_.steps;
  }
  void feedback(std::size_t port, const Packet& p) override {
    EXPECT_EQ(port, 0u);
    u_ = p.get<msg::Scalar>().value;
    ++feedbacks;
  }
  Options o_;
  double x_, u_ = 0;
  int k_ = 0;
  static inline std::atomic<int> feedbacks{0};
  static inline int consumed_at_end = 0;
};

// u = -gain x, at the state's own timestamp.
struct Controller : Node {
  struct Options {
    double gain = 0.5;
    static void declare(Schema<Options>& s) { s.param("gain", &Options::gain).doc("gain"); }
  };
  static constexpr const char* kType = "controller";
  static void declare(ContractBuilder& c) {
    c.doc("proportional control")
        .input<msg::Scalar>("state", InputPolicy::kAny, "x")
        .output<msg::Scalar>("command", "u");
  }
  Controller(const Options& o, const NodeContext&) : o_(o) {}
  void process(const InputSet& in, Outputs& out) override {
    out.emit("command", in.timestamp(), msg::Scalar{-o_.gain * in.get<msg::Scalar>(0).value});
  }
  Options o_;
};

// Records what it sees.
struct Recorder : Node {
  using Options = NoOptions;
  static constexpr const char* kType = "recorder";
  static void declare(ContractBuilder& c) { c.doc("records").input<msg::Scalar>("in", InputPolicy::kAny, "x"); }
  Recorder(const Options&, const NodeContext&) {}
  void process(const InputSet& in, Outputs&) override { seen.push_back(in.get<msg::Scalar>(0).value); }
  static inline std::vector<double> seen;
};

// A live link that stays silent: no packet ever, but (with promise = true) a promise every
// 5 ms that nothing earlier than the wall clock's sensor time will come. Ends on a stop.
struct Silent : Node {
  struct Options {
    bool promise = true;
    static void declare(Schema<Options>& s) { s.param("promise", &Options::promise).doc("promise bounds"); }
  };
  static constexpr const char* kType = "silent";
  static void declare(ContractBuilder& c) { c.doc("a silent link").output<msg::Scalar>("out", "nothing"); }
  Silent(const Options& o, const NodeContext& ctx) : o_(o), ctx_(ctx) {}
  bool produce(Outputs& out) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (o_.promise) out.promise((std::chrono::steady_clock::now() - t0_).count());
    return !ctx_.stop_requested() && std::chrono::steady_clock::now() - t0_ < std::chrono::seconds(3);
  }
  Options o_;
  NodeContext ctx_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

// Counts the states it has processed (its `link` input sampled, never waited for past its bound).
struct Consumer : Node {
  using Options = NoOptions;
  static constexpr const char* kType = "consumer";
  static void declare(ContractBuilder& c) {
    c.doc("consumes")
        .input<msg::Scalar>("state", InputPolicy::kAny, "x")
        .input<msg::Scalar>("link", InputPolicy::kLatest, "a link", true);
  }
  Consumer(const Options&, const NodeContext&) {}
  void process(const InputSet&, Outputs&) override { ++g_processed; }
};

const NodeRegistry& registry() {
  static NodeRegistry r = [] {
    NodeRegistry reg;
    reg.add(make_node_type<Plant>(), "test");
    reg.add(make_node_type<Controller>(), "test");
    reg.add(make_node_type<Recorder>(), "test");
    reg.add(make_node_type<Silent>(), "test");
    reg.add(make_node_type<Consumer>(), "test");
    return reg;
  }();
  return r;
}

constexpr const char* kLoop = R"([[node]]
name = "plant"
type = "plant"
inputs = { command = "ctl.command" }
back_edges = ["command"]

[[node]]
name = "ctl"
type = "controller"
inputs = { state = "plant.state" }

[[node]]
name = "rec"
type = "recorder"
inputs = { in = "plant.state" }
)";

std::unique_ptr<Graph> build(const std::string& text, Diagnostics& d) {
  return Graph::build(parse_config(text, "loop.toml", ".", d), registry(), d);
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  return at == std::string::npos ? s : s.replace(at, from.size(), to);
}

}  // namespace

TEST(Feedback, ADeclaredBackEdgeClosesALoopAndIsDrawnDashed) {
  Diagnostics d;
  auto g = build(kLoop, d);
  ASSERT_NE(g, nullptr) << d.str();
  EXPECT_TRUE(g->nodes()[0].contract().is_source());  // its only input is a feedback port
  const std::string dot = g->to_dot();
  EXPECT_NE(dot.find("\"ctl\" -> \"plant\""), std::string::npos) << dot;
  EXPECT_NE(dot.find("style=dashed"), std::string::npos) << dot;
}

TEST(Feedback, AnUndeclaredLoopOrAMisdeclaredBackEdgeIsAnErrorThatSaysWhatToWrite) {
  {
    Diagnostics d;
    EXPECT_EQ(build(replace(kLoop, "back_edges = [\"command\"]\n", ""), d), nullptr);
    EXPECT_NE(d.str().find("loop.toml:4:"), std::string::npos) << d.str();
    EXPECT_NE(d.str().find("is a feedback port: it closes a loop, so declare it as one: back_edges = [\"command\"]"),
              std::string::npos)
        << d.str();
  }
  {
    Diagnostics d;
    EXPECT_EQ(build(replace(kLoop, "[\"command\"]", "[\"comand\"]"), d), nullptr);
    EXPECT_NE(d.str().find("names 'comand', which is not an input port; did you mean 'command'?"), std::string::npos)
        << d.str();
  }
  {
    // A back edge into an ordinary port: the loop stays a cycle.
    Diagnostics d;
    const std::string text = std::string(kLoop) + R"(
[[node]]
name = "ctl2"
type = "controller"
inputs = { state = "ctl.command" }
back_edges = ["state"]
)";
    EXPECT_EQ(build(text, d), nullptr);
    EXPECT_NE(d.str().find("input 'state' (any) is not a feedback port; only a feedback port closes a loop "
                           "(controller has no feedback port, so it cannot close a loop)"),
              std::string::npos)
        << d.str();
  }
}

TEST(Feedback, ReplayDeliversEachCommandBeforeTheNextStepDeterministically) {
  for (int run = 0; run < 2; ++run) {
    Diagnostics d;
    auto g = build(kLoop, d);
    ASSERT_NE(g, nullptr) << d.str();
    Recorder::seen.clear();
    Plant::feedbacks = 0;
    const RunStats s = run_graph(*g);
    EXPECT_EQ(s.total_drops(), 0u) << s.table();
    // x_{k+1} = x_k - 0.5 x_k: the command made from step k acts at step k + 1.
    ASSERT_EQ(Recorder::seen.size(), 20u);
    for (std::size_t k = 0; k < Recorder::seen.size(); ++k)
      EXPECT_DOUBLE_EQ(Recorder::seen[k], 10 * std::pow(0.5, double(k))) << "step " << k;
    EXPECT_EQ(Plant::feedbacks, 20);  // every command arrives (the last one after the last produce())
  }
}

TEST(Feedback, RealtimeClosesTheLoopWithoutDeadlock) {
  Diagnostics d;
  const std::string text = std::string(kLoop) + "[executor]\ntype = \"realtime\"\nspeed = 1\n";
  auto g = build(replace(text, "type = \"plant\"\n", "type = \"plant\"\nsteps = 40\n"), d);
  ASSERT_NE(g, nullptr) << d.str();
  Recorder::seen.clear();
  Plant::feedbacks = 0;
  run_graph(*g);
  ASSERT_EQ(Recorder::seen.size(), 40u);
  // Live, a batch is made ahead of its time, so a command acts one or two steps later than in
  // replay; the loop still converges.
  EXPECT_GT(Plant::feedbacks, 20);
  EXPECT_LT(std::abs(Recorder::seen.back()), 0.5);
}

}  // namespace skyfix

namespace skyfix {

// A live link that promises bounds lets its consumers run at the pace of the data (without
// promises they would wait for it to end). end_with ends the run with the plant, though the
// link would go on for 3 s; the run is not "stopped" (no Ctrl-C).
TEST(SourcePromise, ASilentLinkThatPromisesDoesNotHoldItsConsumersBack) {
  Diagnostics d;
  auto g = build(R"([[node]]
name = "plant"
type = "plant"
steps = 30
[[node]]
name = "link"
type = "silent"
[[node]]
name = "use"
type = "consumer"
inputs = { state = "plant.state", link = "link.out" }
[executor]
type = "realtime"
speed = 1
end_with = "plant"
)",
                 d);
  ASSERT_NE(g, nullptr) << d.str();
  g_processed = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const RunStats s = run_graph(*g);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_FALSE(s.stopped);
  EXPECT_LT(wall, 2.0) << "end_with ended the run with the plant, not with the link's own 3 s";
  EXPECT_EQ(g_processed, 30);
  EXPECT_GE(Plant::consumed_at_end, 20) << "the consumer kept pace with the plant";
}

TEST(SourcePromise, EndWithMustNameASource) {
  Diagnostics d;
  EXPECT_EQ(build(std::string(kLoop) + "[executor]\nend_with = \"ctl\"\n", d), nullptr);
  EXPECT_NE(d.str().find("end_with names 'ctl' (controller), which is not a source"), std::string::npos) << d.str();
  Diagnostics d2;
  EXPECT_EQ(build(std::string(kLoop) + "[executor]\nend_with = \"plnt\"\n", d2), nullptr);
  EXPECT_NE(d2.str().find("did you mean 'plant'?"), std::string::npos) << d2.str();
}

TEST(SyncTolerance, IsRefusedOnANodeWithoutSyncInputsAndOutsideItsRangeAtItsLine) {
  {
    Diagnostics d;
    EXPECT_EQ(build(replace(kLoop, "type = \"recorder\"\n", "type = \"recorder\"\nsync_tolerance_s = 0.01\n"), d),
              nullptr);
    EXPECT_NE(d.str().find("loop.toml:15:"), std::string::npos) << d.str();
    EXPECT_NE(d.str().find("sync_tolerance_s of node 'rec': recorder has fewer than two sync inputs"),
              std::string::npos)
        << d.str();
  }
  {
    Diagnostics d;
    EXPECT_EQ(build(replace(kLoop, "type = \"recorder\"\n", "type = \"recorder\"\nsync_tolerance_s = -1\n"), d),
              nullptr);
    EXPECT_NE(d.str().find("sync_tolerance_s must be a number of seconds from 0 to 3600"), std::string::npos)
        << d.str();
  }
}

}  // namespace skyfix
