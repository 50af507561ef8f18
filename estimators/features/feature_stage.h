// A feature stage: any registered node type that turns an Image into Features (the built-in
// sift, orb and akaze, or a plugin's), run in-process where no graph runs it: tiling a map
// (db build, a raster map in tile_matcher) and the bench's map and query frames.
//
//   FeatureStage s(NodeRegistry::global(), StageSpec::parse("sift rootsift=true"));
//   ImageFeaturesFn f = s.make_extractor();            // one per thread
//   msg::Features tile = f(pixels, mask);
//   s.with("n_features", std::int64_t{500});           // the same stage, another count
//
// The contract must fit: an Image input that triggers (other inputs optional) and a Features
// output; otherwise the constructor names the mismatch. A map records type(), params() and
// descriptor_params(): frames must share the type and the descriptor parameters (those not
// declared interchangeable, see ParamSpec) with the map they are matched against.
#pragma once

#include <string>

#include "skyfix/core/graph/inline_node.h"
#include "skyfix/estimators/features/extractor.h"

namespace skyfix {

class FeatureStage {
 public:
  // Throws ConfigError: unknown type (did-you-mean), bad parameters, or a contract that does
  // not fit (its ports named). `what` names the stage in messages ("db build --features").
  // `where`: the config location of the stage, for the messages (empty: `what` names it).
  FeatureStage(const NodeRegistry& registry, StageSpec stage, const std::string& what = "feature stage",
               const SourceLocation& where = {});

  const StageSpec& spec() const { return spec_; }
  const std::string& type() const { return spec_.type; }
  std::string params() const;             // every parameter, defaults filled: "k=v k=v", sorted
  std::string descriptor_params() const;  // the same without the interchangeable ones
  bool has_param(const std::string& name) const;
  // The same stage with `name` set, when the type has that parameter (else unchanged).
  FeatureStage with(const std::string& name, ParamValue value) const;
  // Runs one node of this stage per returned function (not thread-safe: one per thread).
  // Keypoints on mask == 0 are dropped; an empty extractor tag becomes the type's name.
  ImageFeaturesFn make_extractor() const;

 private:
  const NodeRegistry* registry_;
  StageSpec spec_;
  const NodeRegistry::Entry* entry_ = nullptr;
  std::size_t image_port_ = 0, features_port_ = 0;
};

}  // namespace skyfix
