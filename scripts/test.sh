#!/usr/bin/env bash
# The test command (README, CI): installs what is missing, builds everything, runs every ctest test.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
BUILD_DIR=${BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD_DIR" -j"$(nproc)"
# Segments left by killed DDS processes would only waste memory; remove them before the run.
fastdds shm clean >/dev/null 2>&1 || true
ctest --test-dir "$BUILD_DIR" --output-on-failure -j2 --timeout 900 "$@"
