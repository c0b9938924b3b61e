#!/usr/bin/env bash
# The main job (README): simulate a flight in the paper's conditions (IMUs at 100 Hz), identify the wing
# prior from a separate calm calibration flight, replay the flight over DDS through every component
# (vision, the filter in the paper's four configurations and IMU-only, depth), then evaluate the
# recorded estimates and write the report.
#   scripts/run-main.sh [OUT_DIR] [DURATION_S]      (defaults: results/main, 60)
#   SEED=N (default 11): the evaluated flight. Parameters are chosen on tuning flights (seeds >= 100,
#   docs/evaluation.md), so the default is a flight nobody tuned on. SCENARIO=NAME adds an overlay
#   from bringup/scenarios/ (e.g. gusts_x2) on top of the 100 Hz IMUs.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
OUT=$(realpath -m "${1:-results/main}")
DURATION=${2:-60}
SEED=${SEED:-11}
SCENARIOS=(--scenario bringup/scenarios/imu_100hz.yaml)
[ -n "${SCENARIO:-}" ] && SCENARIOS+=(--scenario "bringup/scenarios/${SCENARIO}.yaml")
BUILD_DIR=${BUILD_DIR:-build}

./scripts/install-deps.sh
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD_DIR" -j"$(nproc)" --target flexstereo
FS="$ROOT/$BUILD_DIR/bin/flexstereo"

mkdir -p "$OUT"
step() { printf '\n== %s ==\n' "$*"; }

step "1/5 simulating the flight (${DURATION} s, seed $SEED, ${SCENARIOS[*]}) -> $OUT/dataset"
rm -rf "$OUT/dataset" "$OUT/calibration" "$OUT/estimates" "$OUT/eval"
"$FS" sim --out "$OUT/dataset" --duration "$DURATION" --seed "$SEED" "${SCENARIOS[@]}"

step "2/5 calibration flight (IMU + ground truth only, another seed) -> wing prior"
"$FS" sim --out "$OUT/calibration" --duration 120 --seed 7 --no-images
"$FS" calib --dataset "$OUT/calibration" --out "$OUT/prior.yaml" --config bringup/params/calib.yaml

step "3/5 replaying the flight over DDS through every component (real time)"
fastdds shm clean >/dev/null 2>&1 || true
"$FS" launch bringup/eval_pipeline.yaml --arg dataset="$OUT/dataset" --arg prior="$OUT/prior.yaml" \
  --arg out="$OUT/estimates"

step "4/5 evaluating the recorded estimates"
"$FS" eval --dataset "$OUT/dataset" --estimates "$OUT/estimates" --out "$OUT/eval"

step "5/5 done"
echo "report:  $OUT/eval/report.md"
echo "metrics: $OUT/eval/metrics.json"
echo "plots:   $OUT/eval/plots/"
