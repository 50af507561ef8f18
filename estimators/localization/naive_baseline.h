// The naive approach the tile matcher is measured against (naip-nd README's protocol):
// match the frame against every tile with brute-force kNN and a 0.75 ratio test, fit a
// RANSAC homography (5 px), keep the tile with the most inliers. No retrieval, no gates:
// any model found is reported as a fix (status ok), as a plain OpenCV script would.
#pragma once

#include "skyfix/estimators/localization/tile_matcher.h"

namespace skyfix {

LocalizeResult naive_localize(const msg::Features& query, const MapDatabase& db);

}  // namespace skyfix
