#!/bin/sh
# Ground station container entry point: runs bringup/ground.yaml, recording to /data/ground.mcap, with
# the participant profile FLEXSTEREO_PARTICIPANT (flexstereo_ground, or flexstereo_ground_secure for
# DDS-Security) and the given extra arguments (e.g. --arg out=/data/flight2.mcap).
set -eu
BRINGUP=${FLEXSTEREO_BRINGUP:-/etc/flexstereo/bringup}
exec flexstereo launch "$BRINGUP/ground.yaml" --arg participant="${FLEXSTEREO_PARTICIPANT:-flexstereo_ground}" \
  --arg out="${FLEXSTEREO_DATA:-/data}/ground.mcap" "$@"
