#!/usr/bin/env bash
# naip-nd leave-one-year-out: queries of each year against one map of the other five years
# (a multi-year map, `skyfix db build --map A --map B ...`), SIFT + RANSAC (bench/vgps_eval.cc).
#
#   scripts/naip_leave_one_out.sh [COUNT] [OUT.csv]   # defaults: 20 frames per year, out/bench/naip_loo.csv
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
data=${SKYFIX_DATA:-$here/../shared/data}/naip-nd
count=${1:-20}
out=${2:-$here/out/bench/naip_loo.csv}
[[ -d $data ]] || { echo "naip_leave_one_out: $data not found (set SKYFIX_DATA)" >&2; exit 1; }
mkdir -p "$(dirname "$out")"
rm -f "$out"
years=(20090818 20100629 20120731 20140720 20160816 20180716)
for q in "${years[@]}"; do
  maps=""
  for m in "${years[@]}"; do
    [[ $m == "$q" ]] && continue
    maps="$maps${maps:+,}$data/m_4709963_se_14_1_$m.tif"
  done
  echo "== queries $q, one map of the other five years" >&2
  "$here/build/bin/vgps_eval" --map "$maps" --queries-from "$data/m_4709963_se_14_1_$q.tif" \
    --features sift --filters ransac --count "$count" --csv "$out" 2>/dev/null
done
echo "naip_leave_one_out: wrote $out" >&2
