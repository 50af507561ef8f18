#!/usr/bin/env bash
# The simulated live run with an autopilot over MAVLink (make live-run-mavlink; docs/deploy.md):
# ten minutes of flight at 10 Hz on one core. The camera is video_capture on the flight's
# recording; an autopilot stand-in on node-mavlink (scripts/mavlink/autopilot.mjs, installed from
# npm) streams the same flight's IMU, attitude, barometer and GNSS over signed MAVLink on UDP
# loopback and decodes the GPS_INPUT and ODOMETRY skyfix sends back (configs/live/
# vehicle_mavlink.toml).
#
#   scripts/live_run_mavlink.sh [BUILD_DIR]   # writes out/live-mavlink/: stats.txt, fused.csv, back.csv, summary.txt
# Port: 14550 on 127.0.0.1 must be free.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
DATA=out/sim/live
OUT=out/live-mavlink
PEER=$BUILD/test-peers/mavlink
skyfix=$BUILD/bin/skyfix
scripts/mavlink/install.sh "$PEER"
if [[ ! -f $DATA/frames.avi ]]; then
  echo "live-run-mavlink: simulating the ten-minute flight (configs/sim/live.toml, a few minutes)"
  "$skyfix" simulate configs/sim/live.toml
fi
rm -rf "$OUT" && mkdir -p "$OUT"
(umask 077 && head -c 24 /dev/urandom | base64 > "$OUT/mavlink.key")  # a passphrase: both sides hash it with SHA-256
node "$PEER/autopilot.mjs" --dataset "$DATA" --port 14550 --key "$(cat "$OUT/mavlink.key")" \
  --log "$OUT/back.csv" --summary "$OUT/autopilot.json" >"$OUT/autopilot.log" 2>&1 &
ap=$!
trap 'kill $ap 2>/dev/null || true' EXIT
echo "live-run-mavlink: the flight runs in real time, about 10 minutes, on one core"
taskset -c 0 "$skyfix" run configs/live/vehicle_mavlink.toml --stats >"$OUT/stats.txt" 2>"$OUT/run.log"
wait $ap || true
"$skyfix" eval --truth $DATA/truth.csv --est "$OUT/fused.csv" >"$OUT/eval.txt" 2>&1 || true
{
  tail -1 "$OUT/autopilot.log"
  echo "GPS_INPUT decoded by node-mavlink: $(grep -c ',GPS_INPUT,' "$OUT/back.csv"), ODOMETRY: $(grep -c ',ODOMETRY,' "$OUT/back.csv"), signature failures: $(grep -c ',false$' "$OUT/back.csv" || true)"
  grep STATUSTEXT "$OUT/back.csv" | sed -E 's/^([0-9.]+),STATUSTEXT,.*"([^"]*)".*/STATUSTEXT at \1 s: \2/' || true
  grep -E "^late source batches|^  ap " "$OUT/stats.txt" || true
  head -3 "$OUT/eval.txt"
} | tee "$OUT/summary.txt"
