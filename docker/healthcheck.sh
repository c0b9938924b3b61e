#!/bin/sh
# The images' HEALTHCHECK: `flexstereo health` listens on /diagnostics with the container's own QoS files
# and participant profile (FLEXSTEREO_PARTICIPANT, so it authenticates like the container's processes)
# and exits 0 as soon as every component in FLEXSTEREO_HEALTH_REQUIRE reports OK or WARN, 1 when one
# reports ERROR/STALE or stays silent for FLEXSTEREO_HEALTH_WINDOW_S seconds.
set -eu
QOS=${FLEXSTEREO_BRINGUP:-/etc/flexstereo/bringup}/qos
exec flexstereo --log-level warn health --qos "$QOS/flexstereo_qos.xml" --qos "$QOS/telemetry_qos.xml" \
  --qos "$QOS/secure_qos.xml" --participant "$FLEXSTEREO_PARTICIPANT" --require "$FLEXSTEREO_HEALTH_REQUIRE" \
  --duration "${FLEXSTEREO_HEALTH_WINDOW_S:-10}"
