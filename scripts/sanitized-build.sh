#!/usr/bin/env bash
# Configures and builds the one sanitized tree that both the sanitize and the fuzz suites use:
# clang, ASan + UBSan (any report aborts), libFuzzer coverage where fuzzed input is read (FLEXSTEREO_FUZZ), -O1 with
# line tables only (enough for symbolized stacks; full -g costs ~15% more compile time for no use here).
# clang compiles this tree about twice as fast as gcc at these flags, and one tree instead of two saves
# the second build. NDEBUG as in Release, so the code under test is the flown code; no benchmarks.
# Usage: scripts/sanitized-build.sh [target...]   env: BUILD_DIR (build-sanitize), JOBS (2)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build-sanitize}
JOBS=${JOBS:-2}
./scripts/install-deps.sh
flags="-O1 -gline-tables-only -DNDEBUG"
CC=clang CXX=clang++ cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="$flags" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$flags" \
  -DFLEXSTEREO_FUZZ=ON -DFLEXSTEREO_SANITIZE=address,undefined -DFLEXSTEREO_BUILD_BENCHMARKS=OFF >/dev/null
start=$(date +%s)
cmake --build "$BUILD_DIR" -j"$JOBS" ${1:+--target "$@"}
echo "sanitized-build: $BUILD_DIR built in $(( $(date +%s) - start )) s"
