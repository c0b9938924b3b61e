#!/usr/bin/env bash
# Configures and builds the one sanitized tree that both the sanitize and the fuzz suites use:
# clang, ASan + UBSan (any report aborts), libFuzzer coverage where fuzzed input is read (FLEXSTEREO_FUZZ), -O1 with
# line tables only (enough for symbolized stacks; full -g costs ~15% more compile time for no use here).
# clang compiles this tree about twice as fast as gcc at these flags, and one tree instead of two saves
# the second build. NDEBUG as in Release, so the code under test is the flown code; no benchmarks.
# A unity build (CMake batches of 8 sources per target): most of this tree's compile time is parsing the
# same Fast DDS, OpenCV and Eigen headers again in every source. Cold, no ccache, 2 cores: the whole tree
# in 550 s (the last non-unity cold build, of a smaller tree, took 1270 s); flexstereo_core with the
# generated messages 122 s -> 57 s, side by side in one session. Unity sources
# name their files by absolute path, so ccache hits only clones at the same path; a clone elsewhere
# rebuilds this tree (~9 min) where it would otherwise hit.
# Usage: scripts/sanitized-build.sh [target...]   env: BUILD_DIR (build-sanitize), JOBS (2)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build-sanitize}
JOBS=${JOBS:-2}
./scripts/install-deps.sh
flags="-O1 -gline-tables-only -DNDEBUG"
CC=clang CXX=clang++ cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="$flags" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$flags" \
  -DFLEXSTEREO_FUZZ=ON -DFLEXSTEREO_SANITIZE=address,undefined -DFLEXSTEREO_BUILD_BENCHMARKS=OFF \
  -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=8 >/dev/null
start=$(date +%s)
cmake --build "$BUILD_DIR" -j"$JOBS" ${1:+--target "$@"}
echo "sanitized-build: $BUILD_DIR built in $(( $(date +%s) - start )) s"
