#!/usr/bin/env bash
# The scenario suite through the path that flies: the main job's flight (seed SEED, default 11, IMUs at
# 100 Hz, the calm-day prior) once plain and once under each overlay of bringup/scenarios/, each replayed
# over DDS and scored from its recording, then one table (OUT/scenarios.md).
#   scripts/run-scenarios.sh [OUT_DIR] [DURATION_S]   (defaults: results/scenarios, 40)
#   SCENARIOS="gusts_x2 imu_bias" picks overlays (default: every file there but imu_100hz, the base).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=$(realpath -m "${1:-results/scenarios}")
DURATION=${2:-40}
SEED=${SEED:-11}
if [ -z "${SCENARIOS:-}" ]; then
  SCENARIOS=$(for f in bringup/scenarios/*.yaml; do n=$(basename "$f" .yaml); [ "$n" = imu_100hz ] || echo "$n"; done)
fi
ROWS=()
for NAME in none $SCENARIOS; do
  printf '\n=== scenario %s ===\n' "$NAME"
  if [ "$NAME" = none ]; then
    SEEDS="$SEED" scripts/run-main.sh "$OUT/$NAME" "$DURATION"
  else
    SEEDS="$SEED" SCENARIO="$NAME" scripts/run-main.sh "$OUT/$NAME" "$DURATION"
  fi
  ROWS+=("$NAME=$OUT/$NAME/seed$SEED/eval")
done
build/bin/flexstereo eval --compare "${ROWS[@]}" --out "$OUT"
