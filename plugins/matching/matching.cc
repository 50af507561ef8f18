// matcher: descriptor matching between a query stream and the latest train features;
// sequential_matcher: each frame against the previous one.
#include <optional>

#include "skyfix/core/msg/vision.h"
#include "skyfix/core/plugin/plugin_abi.h"
#include "skyfix/estimators/matching/matcher.h"

namespace skyfix::matching {
namespace {

class Matcher final : public Node {
 public:
  using Options = MatcherOptions;
  static constexpr const char* kType = "matcher";
  static void declare(ContractBuilder& c) {
    c.doc("matches query features against the latest train features (ratio test, mutual check)")
        .input<msg::Features>("query", InputPolicy::kAny, "features of each new frame")
        .input<msg::Features>("train", InputPolicy::kLatest, "features to match against (a reference frame, a map tile)")
        .output<msg::Matches>("matches", "putative matches, at the query's timestamp (nothing before a train arrives)");
  }
  Matcher(const Options& o, const NodeContext&) : o_(o) {}
  void process(const InputSet& in, Outputs& out) override {
    if (!in.has(1)) return;
    msg::Matches m;
    m.query = in.get<msg::Features>(0);
    m.train = in.get<msg::Features>(1);
    m.matches = match_features(m.query, m.train, o_);
    out.emit(0, Packet::make(in.timestamp(), std::move(m)));
  }

 private:
  Options o_;
};

// Frame-to-frame matching for odometry on photos too far apart for optical flow.
class SequentialMatcher final : public Node {
 public:
  using Options = MatcherOptions;
  static constexpr const char* kType = "sequential_matcher";
  static void declare(ContractBuilder& c) {
    c.doc("matches each frame's features against the previous frame's (odometry on widely spaced photos)")
        .description("The same Matches as klt_tracker gives (query = this frame, train = the previous one), so "
                     "homography_odometry takes either: KLT for video, descriptors for photos seconds apart.")
        .input<msg::Features>("features", InputPolicy::kAny, "features of each frame")
        .output<msg::Matches>("matches", "previous -> this frame, at this frame's timestamp (empty on the first)");
  }
  SequentialMatcher(const Options& o, const NodeContext&) : o_(o) {}
  void process(const InputSet& in, Outputs& out) override {
    msg::Matches m;
    m.query = in.get<msg::Features>(0);
    if (previous_) {
      m.train = *previous_;
      m.matches = match_features(m.query, m.train, o_);
    }
    previous_ = m.query;
    out.emit(0, Packet::make(in.timestamp(), std::move(m)));
  }

 private:
  Options o_;
  std::optional<msg::Features> previous_;
};

}  // namespace
}  // namespace skyfix::matching

SKYFIX_PLUGIN(matching, "0.1.0", "MIT", "descriptor matching: brute force and FLANN",
              skyfix::make_node_type<skyfix::matching::Matcher>(),
              skyfix::make_node_type<skyfix::matching::SequentialMatcher>())
