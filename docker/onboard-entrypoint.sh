#!/bin/sh
# Onboard container entry point: makes the wing prior on first start (a simulated calibration flight
# and `flexstereo calib`; a real aircraft mounts its own prior.yaml and sensor.yaml into /data), then
# runs bringup/onboard.yaml with the given extra arguments (e.g. --arg participant=flexstereo_link_secure).
set -eu
DATA=${FLEXSTEREO_DATA:-/data}
BRINGUP=${FLEXSTEREO_BRINGUP:-/etc/flexstereo/bringup}
if [ ! -f "$DATA/prior.yaml" ]; then
  flexstereo sim --out "$DATA/calibration" --duration 60 --seed 11 --no-images
  flexstereo calib --dataset "$DATA/calibration" --out "$DATA/prior.yaml"
fi
SENSOR=${FLEXSTEREO_SENSOR:-$DATA/calibration/sensor.yaml}
exec flexstereo launch "$BRINGUP/onboard.yaml" --arg prior="$DATA/prior.yaml" --arg sensor="$SENSOR" "$@"
