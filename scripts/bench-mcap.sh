#!/usr/bin/env bash
# MCAP streaming benchmark: writes a GB-sized recording of 720x480 stereo pairs (20 Hz) and two 200 Hz IMUs
# to /tmp, replays it as fast as possible through the library path `mcap play` uses (Playback) and through
# `flexstereo mcap play --rate 0` itself (DDS publishers, no readers), and prints seconds per GiB and peak
# RSS of each. The recording is deleted at the end. Not part of CI (minutes, GBs of disk).
# Usage: scripts/bench-mcap.sh          env: GB (2), COMPRESSION (zstd), BUILD_DIR (build), SKIP_BUILD=1,
#                                            FILE (/tmp/flexstereo_bench_<pid>.mcap), ROS_DOMAIN_ID (78)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=$(realpath -m "${BUILD_DIR:-build}")
GB=${GB:-2}
COMPRESSION=${COMPRESSION:-zstd}
FILE=${FILE:-/tmp/flexstereo_bench_$$.mcap}
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-78}
if [ "${SKIP_BUILD:-0}" != 1 ]; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$BUILD_DIR" -j"$(nproc)" --target flexstereo bench_mcap
fi
FS="$BUILD_DIR/bin/flexstereo"
[ -x "$FS" ] || FS="$BUILD_DIR/components/cli/flexstereo"
BENCH="$BUILD_DIR/tests/record/bench_mcap"
trap 'rm -f "$FILE"' EXIT

"$BENCH" write "$FILE" --gb "$GB" --compression "$COMPRESSION"
"$FS" mcap info "$FILE"
sync
"$BENCH" read "$FILE"
"$BENCH" rss -- "$FS" mcap play "$FILE" --rate 0
