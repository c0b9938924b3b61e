#!/usr/bin/env bash
# The main job (README): simulate held-out flights in the paper's conditions (IMUs at 100 Hz), identify
# the wing prior from a separate calm calibration flight, replay each flight over DDS through every
# component (vision, the filter in the paper's four configurations and IMU-only, depth) while a recorder
# writes what they publish to MCAP, then score each recording and summarise the flights.
#   scripts/run-main.sh [OUT_DIR] [DURATION_S]      (defaults: results/main, 40)
#   SEEDS="11 12 13" (default): the evaluated flights. Parameters are chosen on tuning flights (seeds >= 100,
#   docs/evaluation.md), so the defaults are flights nobody tuned on. SCENARIO=NAME adds an overlay from
#   bringup/scenarios/ (e.g. gusts_x2) on top of the 100 Hz IMUs. RATE=r replays at r x real time.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=$(realpath -m "${1:-results/main}")
DURATION=${2:-40}
read -r -a SEED_LIST <<<"${SEEDS:-11 12 13}"
SCENARIOS=(--scenario bringup/scenarios/imu_100hz.yaml)
[ -n "${SCENARIO:-}" ] && SCENARIOS+=(--scenario "bringup/scenarios/${SCENARIO}.yaml")
BUILD_DIR=${BUILD_DIR:-build}

# shellcheck source=scripts/pipeline-tools.sh
. scripts/pipeline-tools.sh
FS=$(realpath "$FS")

mkdir -p "$OUT"
step() { printf '\n== %s ==\n' "$*"; }
N=$((${#SEED_LIST[@]} + 2))

step "1/$N calibration flight (seed 7, IMU + ground truth only, no scenario) -> wing prior"
calibration_prior "$OUT"

EVALS=()
k=1
for SEED in "${SEED_LIST[@]}"; do
  k=$((k + 1))
  F="$OUT/seed$SEED"
  step "$k/$N flight seed $SEED (${DURATION} s, ${SCENARIOS[*]}): simulate, replay over DDS (real time), score the recording"
  rm -rf "$F"
  "$FS" sim --out "$F/dataset" --duration "$DURATION" --seed "$SEED" "${SCENARIOS[@]}"
  fastdds shm clean >/dev/null 2>&1 || true
  "$FS" launch bringup/eval_pipeline.yaml --arg dataset="$F/dataset" --arg prior="$OUT/prior.yaml" \
    --arg out="$F/flight.mcap" --arg rate="${RATE:-1.0}"
  "$FS" eval --dataset "$F/dataset" --mcap "$F/flight.mcap" --prior "$OUT/prior.yaml" --out "$F/eval"
  EVALS+=("$F/eval")
done

step "$N/$N summary of the ${#SEED_LIST[@]} flights"
"$FS" eval --summarize "${EVALS[@]}" --out "$OUT"
echo "each flight: $OUT/seed<N>/eval/report.md (plots/ beside it)"
