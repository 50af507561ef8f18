#!/usr/bin/env bash
# The map scale study (docs/results.md, "Maps larger than memory"): generated worlds at
# 0.5 m/px, each built into a tile database, then 30 frames of 512 px cut from it localized
# with no prior by `skyfix locate` (peak memory, the user's path) and by build/bin/map_scale
# (open time, retrieval recall, per-frame time on one core, false fixes), with the frames'
# ground resolution known (a camera's focal length and height).
#
#   scripts/map_scale.sh                      # every world below (~40 min on 2 cores)
#   WORLDS="1 16" scripts/map_scale.sh        # some of them
#   OUT=/tmp/scale scripts/map_scale.sh       # where the worlds and databases go (default out/map_scale)
#
# Worlds, named by their area in km²: 1 (2048 px), 16 (8192 px), 67 (16384 px, the largest one
# raster the simulator makes), 100 (2 x 2 rasters of 10240 px: a map of several files, each
# generated in bounded memory). Objects (parcels, roads, villages, lakes, trees) keep the
# density of configs/sim/default.toml's 4096 px world. The 67 km² world also gets 300 frames
# and 60 frames of another world (outside the map): the false-fix count. Each database is
# built with 2 threads and (its build time) with 1; results go to $OUT/results.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-build/bin}
OUT=${OUT:-out/map_scale}
WORLDS=${WORLDS:-"1 16 67 100"}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
RESULTS="$OUT/results.txt"
log() { echo "$*" | tee -a "$RESULTS"; }

# world NAME SIZE_PX LAT LON SEED: $OUT/NAME/NAME.tif, its objects at the default density.
world() {
  local name=$1 size=$2 lat=$3 lon=$4 seed=$5 dir="$OUT/$1"
  [[ -f "$dir/$name.tif" ]] && return
  mkdir -p "$dir"
  local f
  f=$(python3 -c "print(($size / 4096.0) ** 2)")
  /usr/bin/time -f "simulate $name: %e s, peak %M KB" "$BIN/skyfix" simulate -q configs/sim/world.toml \
    --set world.seed=$seed --set world.size_px=$size --set world.center_lat_deg=$lat --set world.center_lon_deg=$lon \
    --set world.fields=$(python3 -c "print(round(90 * $f))") --set world.roads=$(python3 -c "print(max(1, round(7 * $f)))") \
    --set world.villages=$(python3 -c "print(max(1, round(6 * $f)))") --set world.lakes=$(python3 -c "print(max(1, round(3 * $f)))") \
    --set world.trees=$(python3 -c "print(round(9000 * $f))") --set output.path="\"$dir/ds\"" 2>&1 | tee -a "$RESULTS"
  mv "$dir/ds/world.tif" "$dir/$name.tif"
  rm -rf "$dir/ds"
}

# queries DIR RASTER COUNT SEED
queries() {
  [[ -f "$1/truth.csv" ]] || "$BIN/skyfix" queries --map "$2" --out "$1" --count "$3" --size 512 --seed "$4" >/dev/null
}

study() {  # study NAME RASTER...
  local name=$1
  shift
  local db="$OUT/$name/map.db" maps=() qdirs=()
  for r in "$@"; do maps+=(--map "$r"); done
  local names=""
  for r in "$@"; do names+=" $(basename "$r")"; done
  log "== $name km²:$names"
  if [[ ! -f "$db" ]]; then
    /usr/bin/time -f "db build, 2 threads: %e s, peak %M KB" "$BIN/skyfix" db build -q "${maps[@]}" --threads 2 --out "$db" 2>&1 | tee -a "$RESULTS"
    /usr/bin/time -f "db build, 1 thread: %e s, peak %M KB" "$BIN/skyfix" db build -q "${maps[@]}" --threads 1 --out "$OUT/$name/map1.db" 2>&1 | tee -a "$RESULTS"
    rm -f "$OUT/$name/map1.db"
  fi
  log "database: $(du -m "$db" | cut -f1) MB, $("$BIN/skyfix" db info "$db" | grep -E '^tiles:')"
  local per=$(( (30 + $# - 1) / $# )) k=0
  for r in "$@"; do
    queries "$OUT/$name/q$k" "$r" "$per" $((k + 1))
    qdirs+=(--queries "$OUT/$name/q$k")
    k=$((k + 1))
  done
  # The user's path: skyfix locate on the frames of the first raster, with a known scale.
  /usr/bin/time -f "skyfix locate: %e s, peak %M KB" "$BIN/skyfix" locate --map "$db" --images "$OUT/$name/q0" \
    --out "$OUT/$name/fixes.csv" --set scale.focal_px=500 --set scale.height_m=250 --set scale.oversample=1 2>&1 |
    grep -E "locate:|peak" | tee -a "$RESULTS"
  taskset -c 0 "$BIN/map_scale" --map "$db" "${qdirs[@]}" --gsd-known --frames 30 | tee -a "$RESULTS"
}

for w in $WORLDS; do
  case $w in
    1) world 1 2048 47.0 9.0 11; study 1 "$OUT/1/1.tif" ;;
    16) world 16 8192 47.0 9.0 12; study 16 "$OUT/16/16.tif" ;;
    67)
      world 67 16384 47.0 9.0 13
      world outside 4096 47.5 9.5 99
      study 67 "$OUT/67/67.tif"
      queries "$OUT/67/q300" "$OUT/67/67.tif" 300 7
      queries "$OUT/67/outside" "$OUT/outside/outside.tif" 60 8
      log "-- 67 km²: 300 frames, and 60 from another world"
      "$BIN/map_scale" --map "$OUT/67/map.db" --queries "$OUT/67/q300" --outside "$OUT/67/outside" --gsd-known |
        grep -E "localized|outside|recall" | tee -a "$RESULTS"
      ;;
    100)
      # 2 x 2 worlds of 5.12 km, 10 m apart: one map of four files.
      dlat=$(python3 -c "print(2565 / 111195.0)")
      dlon=$(python3 -c "import math; print(2565 / (111195.0 * math.cos(math.radians(47.0))))")
      k=0
      for sy in -1 1; do
        for sx in -1 1; do
          world "100-$k" 10240 "$(python3 -c "print(47.0 + $sy * $dlat)")" "$(python3 -c "print(9.0 + $sx * $dlon)")" $((20 + k))
          k=$((k + 1))
        done
      done
      mkdir -p "$OUT/100"
      study 100 "$OUT/100-0/100-0.tif" "$OUT/100-1/100-1.tif" "$OUT/100-2/100-2.tif" "$OUT/100-3/100-3.tif"
      ;;
    *) echo "map_scale.sh: unknown world '$w' (1, 16, 67, 100)" >&2; exit 2 ;;
  esac
done
echo "map_scale.sh: results in $RESULTS"
