// Feature Group Matching (FGM), after the visual GPS paper: a match is kept when the
// spatial layout of its neighbouring matches agrees in the two images.
//
// Exact definition (the paper leaves details out; see docs/fgm.md for the reasoning):
//   For a match k with points q_k (query) and t_k (train), its group is the K matches whose
//   query points are nearest to q_k. A reference P of the group, at distance d (query) and
//   d' (train) from the feature, fixes scale and orientation on each side. Every other group
//   member j falls in a cell (ring, sector) of the space around the feature:
//     ring   from the normalised inverse distance rho = d / r_j: the circles rho = 1/i,
//            i = 1..M-1 (radius d/i in the rho plane, i.e. r = i d in the image) cut M rings;
//            members nearer than P (rho > 1) are ring 0, beyond (M - 1) d the last ring;
//     sector the angle of (p_j - p_k) minus the angle of (P - p_k), cut by L half-lines.
//   The member agrees when its cell is the same in both images (computed with d, angle(P)
//   on the query side and d', angle(P') on the train side). The score of k is the largest
//   number of agreeing members over the R references nearest to it, and k is kept when the
//   score reaches the pass's threshold. There are `passes` passes; pass p (1-based) draws
//   groups from the matches kept by pass p-1 (all matches for p = 1) and keeps a match when
//   max(2, min_agreeing * p / passes) members agree: loose first, `min_agreeing` last.
// The group descriptor is invariant to rotation, scale and translation between the images,
// and tolerant of mild perspective, so FGM can run before RANSAC or instead of it. "Instead"
// means FGM is the outlier stage and the model is fitted by least median of squares (no
// inlier threshold, no consensus loop): FGM's precision (about 0.95 at 70% outliers, see
// docs/results.md) is well inside LMedS's 50% breakdown point.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

#include "skyfix/core/params/params.h"

namespace skyfix {

struct FgmOptions {
  int group_size = 24;   // K
  int rings = 3;         // M
  int sectors = 8;       // L
  int references = 4;    // R
  int min_agreeing = 6;
  int passes = 3;
  static void declare(Schema<FgmOptions>& s);
};

// One flag per match (1 = kept). `query`/`train` hold the matched points, pair by pair.
std::vector<unsigned char> fgm_filter(const std::vector<cv::Point2f>& query, const std::vector<cv::Point2f>& train,
                                      const FgmOptions& o);

}  // namespace skyfix
