#!/usr/bin/env bash
# The paper's IMU-noise sweep (Fig. "noise") through the path that flies: for each held-out flight and
# each noise variance multiple m, the flight's IMUs are re-simulated with their white noise and bias walk
# scaled by sqrt(m) (same seed: same flight, same images, which are rendered once), the filters are told
# the same (a parameter overlay `imu: {noise_scale: sqrt(m)}`), everything is replayed over DDS through
# bringup/eval_pipeline.yaml and scored from its recording; then one table and plot (OUT/noise_sweep.md).
#   scripts/run-noise-sweep.sh [OUT_DIR] [DURATION_S]      (defaults: results/noise_sweep, 40)
#   SEEDS="11 12 13" (default; held out, docs/evaluation.md), MULTIPLES="1 2 4 8 16 32" (the paper's axis),
#   RATE=r replays at r x real time (default 1). The prior comes from the calm calibration flight (seed 7).
#   Each flight's recording and depth maps are deleted once scored (KEEP=1 keeps them: ~2 GB a flight).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=$(realpath -m "${1:-results/noise_sweep}")
DURATION=${2:-40}
read -r -a SEED_LIST <<<"${SEEDS:-11 12 13}"
read -r -a MULTIPLE_LIST <<<"${MULTIPLES:-1 2 4 8 16 32}"
BASE=bringup/scenarios/imu_100hz.yaml
BUILD_DIR=${BUILD_DIR:-build}
# shellcheck source=scripts/pipeline-tools.sh
. scripts/pipeline-tools.sh

mkdir -p "$OUT"
step() { printf '\n== %s ==\n' "$*"; }
runs=$((${#SEED_LIST[@]} * ${#MULTIPLE_LIST[@]}))

step "calibration flight (seed 7, IMU + ground truth only) -> wing prior"
calibration_prior "$OUT"

SWEEP=()
k=0
for SEED in "${SEED_LIST[@]}"; do
  IMAGES="$OUT/seed$SEED/images"
  step "seed $SEED: the flight's images (${DURATION} s, rendered once for every noise level)"
  rm -rf "$IMAGES"
  "$FS" sim --out "$IMAGES" --duration "$DURATION" --seed "$SEED" --scenario "$BASE"
  for M in "${MULTIPLE_LIST[@]}"; do
    k=$((k + 1))
    F="$OUT/seed$SEED/x$M"
    SCALE=$(awk -v m="$M" 'BEGIN { printf "%.9g", sqrt(m) }')
    step "$k/$runs seed $SEED, noise variance x$M (densities x$SCALE): simulate the IMUs, replay over DDS, score"
    rm -rf "$F"
    "$FS" sim --out "$F/dataset" --duration "$DURATION" --seed "$SEED" --scenario "$BASE" --imu-noise-scale "$SCALE" --no-images
    for d in cam0 cam1 depth0; do  # the images do not depend on the IMU noise
      rm -rf "$F/dataset/mav0/$d"
      ln -s "$IMAGES/mav0/$d" "$F/dataset/mav0/$d"
    done
    printf '# the IMUs of this flight: densities and bias walks x%s of params/filter.yaml\nimu: {noise_scale: %s}\n' \
      "$SCALE" "$SCALE" >"$F/filter_overlay.yaml"
    fastdds shm clean >/dev/null 2>&1 || true
    "$FS" launch bringup/eval_pipeline.yaml --arg dataset="$F/dataset" --arg prior="$OUT/prior.yaml" \
      --arg out="$F/flight.mcap" --arg rate="${RATE:-1.0}" --arg filter_overlay="$F/filter_overlay.yaml"
    "$FS" eval --dataset "$F/dataset" --mcap "$F/flight.mcap" --out "$F/eval" --no-plots
    # A flight's recording and depth maps are ~2 GB; the sweep needs only its metrics (KEEP=1 keeps them).
    [ "${KEEP:-0}" = 1 ] || rm -rf "$F/flight.mcap" "$F/eval/depth"
    SWEEP+=("$M=$F/eval")
  done
done

step "the sweep over ${#SEED_LIST[@]} flight(s)"
"$FS" eval --sweep "${SWEEP[@]}" --out "$OUT"
