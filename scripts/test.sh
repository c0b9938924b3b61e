#!/usr/bin/env bash
# The test command (README, CI): installs what is missing, builds, and runs every suite in turn:
#   release   unit, integration and interop tests of the Release build (ctest; extra arguments go here)
#   sanitize  the same tests built with ASan + UBSan           (scripts/test-sanitize.sh)
#   fuzz      every libFuzzer target briefly over its corpus   (scripts/test-fuzz.sh)
#   deploy    containers, network namespaces, DDS-Security     (scripts/test-deploy.sh)
# All four by default; FLEXSTEREO_SUITES=release,fuzz picks some. Builds go through ccache (cache kept in
# /var/cache/flexstereo/ccache), so a second run on the same machine rebuilds only what changed. The
# sanitize and fuzz suites share one sanitized clang tree (scripts/sanitized-build.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
SUITES=${FLEXSTEREO_SUITES:-release,sanitize,fuzz,deploy}
export CCACHE_DIR=${CCACHE_DIR:-/var/cache/flexstereo/ccache}
export CCACHE_BASEDIR=$PWD  # hash paths relative to the clone, so every clone shares the cache
# -g builds (sanitize, fuzz) would otherwise hash the build directory too; debug info then names the
# directory of the build that filled the cache, which only matters to a debugger.
export CCACHE_NOHASHDIR=1
mkdir -p "$CCACHE_DIR" && ccache --max-size=20G >/dev/null
# CMake >= 3.17 takes these as the default launchers of every build dir the suites configure.
export CMAKE_C_COMPILER_LAUNCHER=ccache CMAKE_CXX_COMPILER_LAUNCHER=ccache

declare -a summary
failed=0
# Every suite runs even when an earlier one fails (a red release suite must not hide the sanitize,
# fuzz or deploy results); the script fails at the end if any did.
run_suite() {
  local name=$1; shift
  local t0=$SECONDS
  echo "=== suite $name ==="
  if "$@"; then
    summary+=("$name: passed in $((SECONDS - t0)) s")
  else
    summary+=("$name: FAILED (exit $?) after $((SECONDS - t0)) s")
    failed=1
  fi
}

# FLEXSTEREO_UNITY=ON builds the release tree in unity batches of 8 sources, as the sanitized tree is:
# cold on 2 cores 552 s instead of ~760 s, most of a compile being the same Fast DDS, OpenCV and Eigen
# headers parsed again. Default ON under CI (CI=true: a clean clone, often a cold cache), OFF for a
# developer's build/, where an edit then recompiles one source instead of its batch.
UNITY=${FLEXSTEREO_UNITY:-$([ "${CI:-}" = true ] && echo ON || echo OFF)}

# Chained with &&: run_suite calls it in an `if`, where set -e does not apply.
release() {
  local build_dir=${BUILD_DIR:-build}
  cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_UNITY_BUILD="$UNITY" \
    -DCMAKE_UNITY_BUILD_BATCH_SIZE=8 &&
    cmake --build "$build_dir" -j"$(nproc)" &&
    # Segments left by killed DDS processes would only waste memory; remove them before the run.
    { fastdds shm clean >/dev/null 2>&1 || true; } &&
    ctest --test-dir "$build_dir" --output-on-failure -j2 --timeout 900 "$@"
}

IFS=, read -r -a selected <<<"$SUITES"
for s in "${selected[@]}"; do
  case "$s" in
    release) run_suite release release "$@" ;;
    sanitize) run_suite sanitize ./scripts/test-sanitize.sh ;;
    fuzz) run_suite fuzz ./scripts/test-fuzz.sh ;;
    deploy) run_suite deploy ./scripts/test-deploy.sh ;;
    *) echo "test.sh: unknown suite '$s' in FLEXSTEREO_SUITES (release, sanitize, fuzz, deploy)" >&2; exit 2 ;;
  esac
done
printf '%s\n' "${summary[@]}"
exit $failed
