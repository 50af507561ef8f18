// Matcher and outlier-filter stages: any registered node type whose contract fits, run
// in-process on one frame/tile pair (a bench cell's matcher or filter in tile_matcher's place).
//
//   MatcherStage m(NodeRegistry::global(), StageSpec::parse("matcher ratio=0.8"));
//   FilterStage f(NodeRegistry::global(), StageSpec::parse("ransac method=\"usac_magsac\""));
//   TileMatcherStages s{m.make(), f.make()};            // one per TileMatcher (not thread-safe)
//
// A matcher stage takes two Features inputs (the frame's first, then the train: a map tile)
// and emits Matches; a filter stage takes Matches and emits Matches (inlier_mask set) and a
// Homography (frame -> train pixels). The constructors name a contract that does not fit.
#pragma once

#include <functional>
#include <vector>

#include <opencv2/core.hpp>

#include "skyfix/core/graph/inline_node.h"
#include "skyfix/core/msg/vision.h"
#include "skyfix/estimators/geometry/robust_fit.h"

namespace skyfix {

// Putative matches of frame `q` against `train` (queryIdx into q).
using MatchFn = std::function<std::vector<cv::DMatch>(const msg::Features& q, const msg::Features& train)>;
// The model and inliers of those matches (FitResult::inliers: one per match).
using FilterFn =
    std::function<FitResult(const msg::Features& q, const msg::Features& train, const std::vector<cv::DMatch>&)>;

class MatcherStage {
 public:
  MatcherStage(const NodeRegistry& registry, StageSpec stage, const std::string& what = "matcher stage",
               const SourceLocation& where = {});
  const StageSpec& spec() const { return spec_; }
  MatchFn make() const;

 private:
  const NodeRegistry* registry_;
  StageSpec spec_;
  std::size_t query_ = 0, train_ = 1, out_ = 0, n_inputs_ = 2;
};

class FilterStage {
 public:
  FilterStage(const NodeRegistry& registry, StageSpec stage, const std::string& what = "filter stage",
              const SourceLocation& where = {});
  const StageSpec& spec() const { return spec_; }
  FilterFn make() const;

 private:
  const NodeRegistry* registry_;
  StageSpec spec_;
  std::size_t in_ = 0, matches_out_ = 0, homography_out_ = 1, n_inputs_ = 1;
};

}  // namespace skyfix
