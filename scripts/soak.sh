#!/usr/bin/env bash
# The soak run (make soak; docs/reliability.md): a one-hour simulated flight through visual GPS,
# odometry and fusion (configs/vgps_vo_fusion.toml) in the realtime executor at SPEED (10)
# times live, so that it takes about six minutes. Samples the process's resident memory every
# second and reports: memory at the end of the warm-up (the first WARMUP_S seconds of the run)
# and at the end, its growth, the queue high-water marks, drops and late source batches (the
# --stats table), and the fused error against the truth (skyfix eval). Exit 1 when memory
# grows by 1 % or more after the warm-up.
#
#   scripts/soak.sh [BUILD_DIR]          # writes out/soak/: rss.csv, stats.txt, summary.txt
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
SPEED=${SPEED:-10}
WARMUP_S=${WARMUP_S:-60}
DATA=out/sim/soak
OUT=out/soak
skyfix=$BUILD/bin/skyfix

if [[ ! -f $DATA/manifest.toml ]]; then
  echo "soak: simulating the one-hour flight (configs/sim/soak.toml, about 1.5 min)"
  "$skyfix" simulate -q configs/sim/soak.toml
fi
mkdir -p "$OUT"
echo "soak: configs/vgps_vo_fusion.toml over $DATA, realtime at speed $SPEED (about $((3600 / SPEED / 60)) min)"
"$skyfix" run configs/vgps_vo_fusion.toml --stats \
  --set data.path=$DATA --set odometry.rig=$DATA/rig.toml --set map.path=$DATA/world.tif \
  --set vgps_log.path=$OUT/vgps.csv --set odometry_log.path=$OUT/odometry.csv --set fused_log.path=$OUT/fused.csv \
  --set executor.type=realtime --set executor.speed=$SPEED --set executor.threads=2 \
  >"$OUT/stats.txt" 2>"$OUT/run.log" &
pid=$!
echo "wall_s,rss_kb" >"$OUT/rss.csv"
t0=$(date +%s.%N)
while kill -0 "$pid" 2>/dev/null; do
  rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
  now=$(awk -v a="$(date +%s.%N)" -v b="$t0" 'BEGIN { printf "%.1f", a - b }')
  [[ -n $rss ]] && echo "$now,$rss" >>"$OUT/rss.csv"
  n=$((${n:-0} + 1))
  ((n % 30 == 0)) && echo "soak: ${now%.*} s of about $((3600 / SPEED)) s, resident memory $((${rss:-0} / 1024)) MiB"
  sleep 1
done
status=0
wait "$pid" || status=$?
if ((status != 0)); then
  echo "soak: the run failed (exit $status):"; tail -20 "$OUT/run.log"; exit 1
fi
"$skyfix" eval --truth $DATA/truth.csv --est "$OUT/fused.csv" >"$OUT/eval.txt" 2>&1 || true
python3 - "$OUT" "$WARMUP_S" <<'PY'
import csv, sys
out, warmup = sys.argv[1], float(sys.argv[2])
rows = [(float(r["wall_s"]), int(r["rss_kb"])) for r in csv.DictReader(open(f"{out}/rss.csv"))]
after = [r for r in rows if r[0] >= warmup]
start, end = after[0][1], after[-1][1]
peak = max(r[1] for r in after)
growth = 100.0 * (end - start) / start
stats = open(f"{out}/stats.txt").read()
lines = [
    f"wall time: {rows[-1][0]:.0f} s ({len(rows)} memory samples)",
    f"resident memory after the {warmup:.0f} s warm-up: {start / 1024:.1f} MiB; at the end: {end / 1024:.1f} MiB; "
    f"peak after warm-up {peak / 1024:.1f} MiB; growth {growth:+.2f} %",
]
summary = "\n".join(lines) + "\n\n" + stats + "\n" + open(f"{out}/eval.txt").read()
open(f"{out}/summary.txt", "w").write(summary)
print(summary)
sys.exit(0 if growth < 1.0 else 1)
PY
