#!/usr/bin/env bash
# End-to-end benchmark of the full single-host pipeline as it ships (bringup/single_host.yaml: player +
# prior, vision + full filter, depth; one process per stage), traced by pipeline_trace:
#   1. real time (the dataset's rates: 20 Hz pairs, 200 Hz IMU by default): latency capture -> published depth map and -> published
#      estimate, p50/p90/p99/max;
#   2. as fast as the pair readers acknowledge (player rate 0): real-time factor = flight seconds
#      turned into depth maps per wall second (and the share of pairs that got one);
#   both: CPU seconds and cores of each process (the launcher's report when it ends).
# Usage: scripts/bench-pipeline.sh [OUT_DIR]        (default results/bench-pipeline)
#   env: BUILD_DIR (build), VISION_NICE (single_host.yaml vision_nice, default 0), DATASET / PRIOR
#        (reuse an existing flight and prior; else a DURATION s flight,
#        default 30, is simulated), SKIP_BUILD=1, ROS_DOMAIN_ID (default 77)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
OUT=$(realpath -m "${1:-results/bench-pipeline}")
BUILD_DIR=$(realpath -m "${BUILD_DIR:-build}")
DURATION=${DURATION:-30}
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-77}
mkdir -p "$OUT"
source scripts/pipeline-tools.sh

if [ -z "${DATASET:-}" ]; then
  DATASET="$OUT/dataset"
  rm -rf "$DATASET"
  "$FS" sim --out "$DATASET" --duration "$DURATION" --seed 1
fi
if [ -z "${PRIOR:-}" ]; then
  PRIOR="$OUT/prior.yaml"
  rm -rf "$OUT/calibration"
  "$FS" sim --out "$OUT/calibration" --duration 60 --seed 7 --no-images
  "$FS" calib --dataset "$OUT/calibration" --out "$PRIOR"
fi

# The shipped single-host launch file; the tracer is the third reader of the pairs.
LAUNCH="$ROOT/bringup/single_host.yaml"

run() {  # run NAME RATE
  fastdds shm clean >/dev/null 2>&1 || true
  "$TRACE" --csv "$OUT/latency_$1.csv" --idle 6 >"$OUT/trace_$1.txt" 2>&1 &
  local tp=$!
  sleep 1
  local t0=$(date +%s.%N)
  "$FS" launch "$LAUNCH" --arg dataset="$DATASET" --arg prior="$PRIOR" --arg rate="$2" --arg min_subscribers=3 --arg vision_nice="${VISION_NICE:-0}" >"$OUT/launch_$1.log" 2>&1
  local t1=$(date +%s.%N)
  wait $tp || true
  echo "== $1 (rate $2): launch ran $(python3 -c "print(round($t1 - $t0, 1))") s, load $(cut -d' ' -f1-3 /proc/loadavg)"
  cat "$OUT/trace_$1.txt"
  # CPU per process, as the launcher reports it when each one ends.
  sed -n "s/.*launch: process '\([a-z_]*\)' ended.* CPU \(.*\)/CPU \1: \2/p" "$OUT/launch_$1.log"
}

FRAMES=$(($(wc -l <"$DATASET/mav0/cam0/data.csv") - 1))
# The pair rate from the stamps (nanoseconds, first column after the header): any camera rate.
PAIR_HZ=$(python3 - "$DATASET/mav0/cam0/data.csv" <<'PY'
import sys
t = [int(l.split(",")[0]) for l in open(sys.argv[1]) if l[:1].isdigit()]
print(round((len(t) - 1) / ((t[-1] - t[0]) * 1e-9), 3))
PY
)
FLIGHT_S=$(python3 -c "print(round($FRAMES / $PAIR_HZ, 2))")
{
  echo "dataset $DATASET: $FRAMES pairs ($FLIGHT_S s at $PAIR_HZ Hz), machine $(nproc) cores"
  run realtime 1.0
  run fastest 0
  python3 - "$OUT/trace_fastest.txt" "$FRAMES" "$PAIR_HZ" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
frames, pair_hz = int(sys.argv[2]), float(sys.argv[3])
depths = int(re.search(r"depth maps (\d+)", text).group(1))
wall = float(re.search(r"last depth map: ([\d.]+) s", text).group(1))
print(f"real-time factor: {depths / pair_hz / wall:.2f} (flight seconds with a depth map per wall second; "
      f"{depths}/{frames} pairs = {100.0 * depths / frames:.1f} % got one)")
PY
} | tee "$OUT/summary.txt"
