#!/usr/bin/env bash
# The naip-nd cross-year matrix: every (map year, query year) pair, sift/orb/akaze with
# ransac and fgm, and the naive approach on the same frames (bench/vgps_eval.cc).
#
#   scripts/naip_matrix.sh [COUNT] [OUT.csv]     # defaults: 30 frames per cell, out/bench/naip_matrix.csv
#   FEATURES=sift FILTERS=ransac NAIVE=0 scripts/naip_matrix.sh 20    # one method (2.5 min)
#   CONTRAST=0.03 ...                                 # SIFT contrast threshold (default OpenCV's 0.04)
#   REFINE=false ...                                  # no homography refinement (tile_matcher refine_homography)
#   MIN_INLIERS=8 ...                                 # tile_matcher min_inliers (the floor under the a contrario test)
#   DENSE=false ...                                   # no dense check (tile_matcher dense_check)
#   python3 scripts/naip_table.py out/bench/naip_matrix.csv   # the Markdown tables of docs/results.md
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
data=${SKYFIX_DATA:-$here/../shared/data}/naip-nd
count=${1:-30}
features=${FEATURES:-sift,orb,akaze}
filters=${FILTERS:-ransac,fgm}
extra=()
[[ -n ${CONTRAST:-} ]] && extra+=(--sift-contrast "$CONTRAST")
[[ -n ${REFINE:-} ]] && extra+=(--refine-homography "$REFINE")
[[ -n ${MIN_INLIERS:-} ]] && extra+=(--min-inliers "$MIN_INLIERS")
[[ -n ${DENSE:-} ]] && extra+=(--dense-check "$DENSE")
naive=--naive
[[ ${NAIVE:-1} == 0 ]] && naive=
out=${2:-$here/out/bench/naip_matrix.csv}
[[ -d $data ]] || { echo "naip_matrix: $data not found (set SKYFIX_DATA)" >&2; exit 1; }
mkdir -p "$(dirname "$out")"
rm -f "$out"
years=(20090818 20100629 20120731 20140720 20160816 20180716)
for m in "${years[@]}"; do
  for q in "${years[@]}"; do
    [[ $m == "$q" ]] && continue
    echo "== map $m queries $q" >&2
    "$here/build/bin/vgps_eval" --map "$data/m_4709963_se_14_1_$m.tif" --queries-from "$data/m_4709963_se_14_1_$q.tif" \
      --features "$features" --filters "$filters" $naive "${extra[@]}" --count "$count" --csv "$out" 2>/dev/null
  done
done
echo "naip_matrix: wrote $out" >&2
