#!/bin/sh
# Onboard container entry point: makes the wing prior on first start (a simulated calibration flight
# and `flexstereo calib`; a real aircraft mounts its own prior.yaml and sensor.yaml into /data), then
# runs bringup/onboard.yaml with the participant profile FLEXSTEREO_PARTICIPANT (flexstereo_link, or
# flexstereo_link_secure for DDS-Security) and the given extra arguments (e.g. --arg sim_rate=0.25).
set -eu
DATA=${FLEXSTEREO_DATA:-/data}
BRINGUP=${FLEXSTEREO_BRINGUP:-/etc/flexstereo/bringup}
if [ ! -f "$DATA/prior.yaml" ]; then
  flexstereo sim --out "$DATA/calibration" --duration 60 --seed 11 --no-images
  flexstereo calib --dataset "$DATA/calibration" --out "$DATA/prior.yaml.part"
  mv "$DATA/prior.yaml.part" "$DATA/prior.yaml"
fi
SENSOR=${FLEXSTEREO_SENSOR:-$DATA/calibration/sensor.yaml}
exec flexstereo launch "$BRINGUP/onboard.yaml" --arg participant="${FLEXSTEREO_PARTICIPANT:-flexstereo_link}" \
  --arg prior="$DATA/prior.yaml" --arg sensor="$SENSOR" "$@"
