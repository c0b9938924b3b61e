#!/usr/bin/env bash
# Soak run (not in CI): a simulated flight of SOAK_MIN minutes (default 30) through the live pipeline in real
# time: live_sim (200 Hz IMU, CAMERA_HZ pairs, default 10: rendering 20 Hz does not fit 2 cores next to
# vision and depth) + prior_publisher, vision + full filter, depth, one process per stage, traced by
# pipeline_trace. Every SAMPLE_S seconds (default 10) it samples RSS, open fds, threads and CPU time of
# every process; at the end scripts/soak/analyse.py writes OUT/soak.csv, OUT/soak.png, OUT/summary.md.
# Fails (exit 1) if, after the first 10 % (warm-up), a process's RSS grows by more than 10 % and 16 MiB,
# its open fds grow by more than 2, or the p50 latency (image -> depth, IMU -> estimate) of the last 20 %
# exceeds that of 10-30 % by more than 50 % and 10 ms.
# Usage: scripts/soak.sh [OUT_DIR]   (default results/soak)   env: SOAK_MIN, CAMERA_HZ, SAMPLE_S,
#        BUILD_DIR (build), SKIP_BUILD=1, ROS_DOMAIN_ID (default 78)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
OUT=$(realpath -m "${1:-results/soak}")
BUILD_DIR=$(realpath -m "${BUILD_DIR:-build}")
SOAK_MIN=${SOAK_MIN:-30}
CAMERA_HZ=${CAMERA_HZ:-10}
SAMPLE_S=${SAMPLE_S:-10}
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-78}
mkdir -p "$OUT"
source scripts/pipeline-tools.sh

# The wing prior from a calibration flight; its sensor.yaml is the rig live_sim flies.
if [ ! -f "$OUT/prior.yaml" ]; then
  rm -rf "$OUT/calibration"
  "$FS" sim --out "$OUT/calibration" --duration 60 --seed 7 --no-images
  "$FS" calib --dataset "$OUT/calibration" --out "$OUT/prior.yaml"
fi
# Simulator defaults with the soak's duration and camera rate (the default racetrack repeats its legs).
sed -e "s/^duration_s: .*/duration_s: $((SOAK_MIN * 60))/" \
    -e "/^camera:/,/^[a-z]/ s/^  rate_hz: .*/  rate_hz: $CAMERA_HZ/" \
    -e "/^camera:/,/^[a-z]/ s/^  write_depth: .*/  write_depth: false/" \
    bringup/params/sim.yaml >"$OUT/soak_sim.yaml"
# bringup/single_host.yaml's estimation and depth processes behind a live simulator instead of the
# dataset player (a launch file has no includes, so this one spells them out; keep the two alike).
cat >"$OUT/soak_launch.yaml" <<YAML
qos: $ROOT/bringup/qos/flexstereo_qos.xml
namespace: /flexstereo
processes:
  - name: sensors
    components:
      - {type: live_sim, name: sim, parameters: {config: $OUT/soak_sim.yaml, rate: 1.0, min_subscribers: 3}}
      - {type: prior_publisher, name: prior, parameters: {prior: $OUT/prior.yaml, sensor: $OUT/calibration/sensor.yaml}}
  - name: estimation
    compute_threads: 1
    components:
      - {type: vision_pose, name: vision, parameters: {vision_file: $ROOT/bringup/params/vision.yaml}}
      - {type: baseline_filter, name: filter, parameters: {mode: full, ekf_file: $ROOT/bringup/params/filter.yaml}}
  - name: depth
    compute_threads: 1
    components:
      - {type: stereo_depth, name: depth, parameters: {depth_file: $ROOT/bringup/params/depth.yaml, publish_preview: true}}
YAML

fastdds shm clean >/dev/null 2>&1 || true
"$TRACE" --csv "$OUT/latency.csv" --idle 15 >"$OUT/trace.txt" 2>&1 &
TRACE_PID=$!
"$FS" launch "$OUT/soak_launch.yaml" >"$OUT/launch.log" 2>&1 &
LAUNCH_PID=$!
trap 'kill $LAUNCH_PID $TRACE_PID 2>/dev/null || true' EXIT
echo "soak: ${SOAK_MIN} min, pairs at ${CAMERA_HZ} Hz, sampling every ${SAMPLE_S} s -> $OUT"

# One row per process per sample: wall time, process (its --process name), pid, RSS, fds, threads, CPU.
SAMPLES="$OUT/samples.csv"
echo "t_s,process,pid,rss_kib,fds,threads,cpu_s" >"$SAMPLES"
TICK=$(getconf CLK_TCK)
T0=$(date +%s)
while kill -0 $LAUNCH_PID 2>/dev/null; do
  now=$(($(date +%s) - T0))
  for pid in $LAUNCH_PID $(pgrep -P $LAUNCH_PID) $TRACE_PID; do
    [ -r /proc/$pid/status ] || continue
    case $pid in
      "$LAUNCH_PID") name=launcher ;;
      "$TRACE_PID") name=pipeline_trace ;;
      *) name=$(tr '\0' ' ' </proc/$pid/cmdline | sed -n 's/.*--process \([^ ]*\).*/\1/p') ;;
    esac
    rss=$(awk '/^VmRSS/ {print $2}' /proc/$pid/status)
    thr=$(awk '/^Threads/ {print $2}' /proc/$pid/status)
    fds=$(ls /proc/$pid/fd 2>/dev/null | wc -l)
    cpu=$(awk -v t=$TICK '{print ($14 + $15) / t}' /proc/$pid/stat)
    echo "$now,$name,$pid,$rss,$fds,$thr,$cpu" >>"$SAMPLES"
  done
  sleep "$SAMPLE_S"
done
wait $LAUNCH_PID && rc=0 || rc=$?
wait $TRACE_PID || true
trap - EXIT
echo "soak: pipeline exited with $rc"; cat "$OUT/trace.txt"
/usr/bin/python3 scripts/soak/analyse.py "$OUT" && ok=0 || ok=$?
[ "$rc" -eq 0 ] && [ "$ok" -eq 0 ]
