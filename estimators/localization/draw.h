// Match pictures, like the papers' figures: the query frame on the left, the tile it was
// matched to on the right, inlier correspondences as lines, and the frame's outline where
// the homography puts it on the tile.
#pragma once

#include <opencv2/core.hpp>

#include "skyfix/estimators/localization/tile_matcher.h"

namespace skyfix {

// `query_image`: the frame (gray or BGR). Without a tile image (a database built without
// images) the right half shows the tile's keypoints on grey. Always returns a BGR image.
// The tile is the result's own (LocalizeResult::map_tile), its pixels and source name from `map`.
cv::Mat draw_localization(const cv::Mat& query_image, const msg::Features& query, const TileMap& map,
                          const LocalizeResult& r);

}  // namespace skyfix
