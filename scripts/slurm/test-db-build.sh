#!/usr/bin/env bash
# make test-slurm: a map built as a 4-task Slurm job array and a dependent merge, on a one-node
# cluster on 127.0.0.1 (local-cluster.sh), holds the same tiles, features, pixels and global
# index as the one-process build, and localizes the same frames to the same fixes. Also: a
# merge with a part missing is refused, naming it. Prints one line a check and
# "N passed, M failed"; exits 1 when any failed.
#
#   scripts/slurm/test-db-build.sh        # needs scripts/slurm/install-slurm.sh, a build (BIN=build/bin)
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=$(cd "${BIN:-build/bin}" && pwd)
export SKYFIX="$BIN/skyfix"
work=$(mktemp -d /tmp/skyfix-slurm.XXXXXX)
chmod 755 "$work"  # the cluster's munge runs as the munge user
cleanup() {
  scripts/slurm/local-cluster.sh stop "$work/cluster" || true
  [[ -n ${SKYFIX_KEEP_TEST_FILES:-} ]] || rm -rf "$work"
}
trap cleanup EXIT
passed=0 failed=0
check() {  # check NAME COMMAND...: one line, counted
  local name=$1
  shift
  if "$@"; then echo "ok: $name"; passed=$((passed + 1)); else echo "FAILED: $name"; failed=$((failed + 1)); fi
}

# A small world, frames cut from it, and the map built in one process.
"$SKYFIX" simulate -q configs/sim/world.toml --set world.size_px=1536 --set output.path="\"$work/ds\""
world="$work/ds/world.tif"
"$SKYFIX" queries --map "$world" --out "$work/q" --count 8 --size 384 >/dev/null
build=(--map "$world" --tile 256 --n-features 600)
"$SKYFIX" db build -q "${build[@]}" --out "$work/whole.db"

# The same map as a job array of 4 parts and a merge.
scripts/slurm/local-cluster.sh start "$work/cluster"
export SLURM_CONF="$work/cluster/slurm.conf"
ids=$(scripts/slurm/submit-db-build.sh 4 "$work/parts" "$work/merged.db" -- "${build[@]}")
echo "$ids"
array=$(echo "$ids" | sed -E 's/^build array ([0-9]+).*/\1/')
merge=$(echo "$ids" | sed -E 's/.*, merge ([0-9]+) .*/\1/')
for _ in $(seq 1 600); do
  [[ -z $(squeue -h 2>/dev/null) ]] && break
  sleep 1
done
state() { scontrol show job "$1" 2>/dev/null | grep -o "JobState=[A-Z_]*" | sort -u | tr '\n' ' '; }
check "the 4 array tasks completed ($(state "$array"))" test "$(state "$array")" = "JobState=COMPLETED "
check "the merge ran after them and completed ($(state "$merge"))" test "$(state "$merge")" = "JobState=COMPLETED "
if [[ ! -f "$work/merged.db" ]]; then
  cat "$work/parts/logs/"* >&2 || true
  echo "$passed passed, $((failed + 1)) failed"
  exit 1
fi

rows() {  # every stored byte of every tile, and every tile's words
  sqlite3 "$1" "SELECT id, source, x, y, w, h, hex(affine), gsd_m, extractor, n_features, hex(keypoints), desc_type,
                desc_cols, hex(descriptors), hex(image), hex(data_cells), desc_scale FROM tiles ORDER BY id;
                SELECT id, hex(words) FROM global_words ORDER BY id;
                SELECT hex(value) FROM global_index;" | md5sum | cut -d' ' -f1
}
count() { "$SKYFIX" db info "$1" | grep -E "^(tiles|features): [0-9]" | tr '\n' ' '; }
check "the same tiles and features ($(count "$work/merged.db"))" test "$(count "$work/merged.db")" = "$(count "$work/whole.db")"
check "the same bytes of every tile and the same global index" test "$(rows "$work/merged.db")" = "$(rows "$work/whole.db")"
for db in whole merged; do
  "$SKYFIX" locate --map "$work/$db.db" --images "$work/q" --out "$work/$db.csv" >/dev/null 2>&1
done
ok=$(grep -c ",ok," "$work/merged.csv" || true)
check "the same fixes of the 8 frames ($ok ok)" cmp -s "$work/whole.csv" "$work/merged.csv"
check "at least 7 of the 8 frames localized" test "$ok" -ge 7

# A part missing: refused, naming it.
out=$("$SKYFIX" db merge "$work/parts/part-0-of-4.db" "$work/parts/part-1-of-4.db" "$work/parts/part-3-of-4.db" \
  --out "$work/bad.db" 2>&1 || true)
check "a merge without part 2/4 names it" grep -q "part 2/4 is missing" <<<"$out"
check "and writes nothing" test ! -e "$work/bad.db"

echo "$passed passed, $failed failed"
((failed == 0))
