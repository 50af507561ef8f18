// Contract suites: checks every plugin of a family must pass. A new plugin is tested by
// adding one line to the family's test (see test/io_plugins_test.cc).
#pragma once

#include <string>

#include "skyfix/core/graph/registry.h"

namespace skyfix::testing {

// Every node type: a lower-case name, a doc line, documented ports and parameters, defaults
// inside their own ranges, unique names, and "same as" outputs that name a real input.
void ExpectWellFormedContract(const NodeRegistry::Entry& entry);

// Sources: given `node_toml`, the node emits at least `min_packets` packets, with strictly
// increasing timestamps on every output, ends by itself, and emits the same thing twice.
void ExpectSourceContract(const std::string& node_toml, std::size_t min_packets, const std::string& base_dir = ".");

// Pass-through nodes (in -> out): every packet comes out once, unchanged, payload shared.
void ExpectPassthroughContract(const std::string& node_toml);

// Feature extractors (image -> features): one Features per frame at its timestamp, keypoints
// inside the frame and off black borders, one descriptor row per keypoint, deterministic.
void ExpectFeatureExtractorContract(const std::string& node_toml);

// Outlier filters (matches -> matches + homography): one mask entry per match, only input
// matches kept, a higher inlier ratio than the input at `outlier_rate`, and a model within
// 2 px of the true one (a similarity, which every model family can represent).
void ExpectOutlierFilterContract(const std::string& node_toml, double outlier_rate = 0.7);

}  // namespace skyfix::testing
