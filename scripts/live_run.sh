#!/usr/bin/env bash
# The simulated live run (make live-run; docs/deploy.md): ten minutes of flight at 10 Hz on one
# core, as a vehicle would run it, with live sources.
#   - camera: video_capture on the flight's recording (frames.avi), played at its own rate;
#   - GNSS: the dataset's fixes as NMEA over UDP into a real gpsd on loopback
#     (configs/live/gnss_feed.toml), and back through gpsd_source;
#   - the vehicle (configs/live/vehicle.toml): odometry on every frame, visual GPS at 1 Hz,
#     fusion, the health report to out/live/health.csv.
# skyfix is pinned to one core (taskset -c 0) and runs one worker thread. Reports deadlines
# (late source batches, the worst lateness), drops, watchdog stalls, step times from the health
# stream, and the fused error against the truth.
#
#   scripts/live_run.sh [BUILD_DIR]       # writes out/live/: stats.txt, health.csv, fused.csv, summary.txt
# Ports: gpsd's defaults, 2947 (its clients) and 10110 (NMEA in); both must be free.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
DATA=out/sim/live
OUT=out/live
skyfix=$BUILD/bin/skyfix
command -v gpsd >/dev/null || { echo "live-run: gpsd is not installed (scripts/install-deps.sh installs it)"; exit 1; }
for port in 2947 10110; do
  if (exec 3<>/dev/tcp/127.0.0.1/$port) 2>/dev/null; then
    echo "live-run: port $port is taken (another gpsd?); stop it first (systemctl stop gpsd.socket gpsd)"; exit 1
  fi
done
if [[ ! -f $DATA/frames.avi ]]; then
  echo "live-run: simulating the ten-minute flight (configs/sim/live.toml, a few minutes)"
  "$skyfix" simulate configs/sim/live.toml
fi
rm -rf "$OUT" && mkdir -p "$OUT"
gpsd -N -n -S 2947 -F "$OUT/gpsd.sock" udp://127.0.0.1:10110 >"$OUT/gpsd.log" 2>&1 &
gpsd_pid=$!
trap 'kill $gpsd_pid 2>/dev/null || true' EXIT
for _ in $(seq 100); do (exec 3<>/dev/tcp/127.0.0.1/2947) 2>/dev/null && break; sleep 0.05; done
echo "live-run: gpsd on 127.0.0.1:2947; the flight runs in real time, about 10 minutes, on one core"
taskset -c 0 "$skyfix" run configs/live/gnss_feed.toml configs/live/vehicle.toml --stats \
  >"$OUT/stats.txt" 2>"$OUT/run.log"
"$skyfix" eval --truth $DATA/truth.csv --est "$OUT/fused.csv" >"$OUT/eval.txt" 2>&1 || true
python3 - "$OUT" <<'PY' | tee "$OUT/summary.txt"
import csv, sys, collections
out = sys.argv[1]
rows = list(csv.DictReader(open(f"{out}/health.csv")))
reports = sorted({r["wall_s"] for r in rows}, key=float)
by = collections.defaultdict(list)
for r in rows:
    by[r["node"]].append(r)
print(f"health: {len(reports)} reports over {float(reports[-1]):.0f} s of wall clock")
print(f"{'node':<14} {'rate_hz':>8} {'p50_ms':>7} {'worst p99_ms':>12} {'max queued':>10} {'drops':>6} {'stalled':>7}")
for node, rs in by.items():
    num = lambda k: [float(r[k]) for r in rs if r[k] not in ("", "nan")]
    rate = num("rate_hz"); p50 = num("p50_ms"); p99 = num("p99_ms")
    mid = sorted(rate)[len(rate) // 2] if rate else 0
    print(f"{node:<14} {mid:>8.1f} {(sorted(p50)[len(p50)//2] if p50 else 0):>7.2f} {(max(p99) if p99 else 0):>12.2f} "
          f"{max(int(r['queued']) for r in rs):>10} {rs[-1]['drops']:>6} {sum(r['stalled'] == '1' for r in rs):>7}")
print(f"late source batches (> 50 ms after due): {rows[-1]['late_batches']}")
PY
grep -E "^late source batches|^stalls|^dropped|^  " "$OUT/stats.txt" | head -20 || true
head -4 "$OUT/eval.txt"
