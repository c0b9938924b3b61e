#!/usr/bin/env bash
# The sanitized tree (scripts/sanitized-build.sh: clang, ASan + UBSan, build-sanitize) and its unit, DDS and
# robustness tests (ctest). Any sanitizer report aborts the process that made it, so the test fails. Known
# leaks of third-party libraries are suppressed in scripts/sanitizers/lsan.supp (each entry says why).
# Usage: scripts/test-sanitize.sh [ctest args...]   env: BUILD_DIR (build-sanitize), JOBS (2),
#        BUILD_TARGETS (default: everything; e.g. "test_dataset test_relative_ekf" with -R to match)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
export BUILD_DIR=${BUILD_DIR:-build-sanitize}
# shellcheck disable=SC2086
./scripts/sanitized-build.sh ${BUILD_TARGETS:-}
fastdds shm clean >/dev/null 2>&1 || true
# new_delete_type_mismatch=0: Debian's Fast DDS 2.9 deletes its statistics reader/writer implementations
# through the base class without a matching sized delete (StatisticsReaderImpl/StatisticsWriterImpl,
# inside libfastrtps; every participant that deletes an endpoint reports it). Not ours to fix.
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_init_order=1:detect_stack_use_after_return=0:symbolize=1:new_delete_type_mismatch=0"
export LSAN_OPTIONS="suppressions=$ROOT/scripts/sanitizers/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$ROOT/scripts/sanitizers/ubsan.supp"
# OpenCV probes for an OpenCL runtime on its first image operation and dlopens libOpenCL (the ICD
# loader), whose dynamic TLS LeakSanitizer's tracer misreads at exit ("Tracer caught signal 11",
# a bogus DTLS range): the leak check then crashes after the test passed. Nothing here uses OpenCL
# (cv::Mat only, no GPU), so the sanitized tests run without the probe and keep their leak check.
export OPENCV_OPENCL_RUNTIME=disabled
# Sanitized code runs 2-5x slower; tests keep their own TIMEOUTs (generous for Release), so no override.
# Default selection: everything but the slow evaluation run, the container deployment tests (they test
# packaging, not memory safety, and would only multiply the CI time) and the `realtime` tests, which
# assert that a pipeline keeps up with a real-time stream: 2-5x slower sanitized stages cannot, and the
# same components run sanitized in the robustness tests (bad IMU, bad pairs over DDS).
[ $# -gt 0 ] || set -- -LE "slow|deploy|realtime"
JUNIT=$(realpath -m "$BUILD_DIR/sanitize-junit.xml")
if ! ctest --test-dir "$BUILD_DIR" --output-on-failure -j2 --output-junit "$JUNIT" "$@"; then
  # LeakSanitizer's own tracer may segfault at exit after a test passed (google/sanitizers#1353): those
  # tests, and only those, run once more. Any other failure, or a second crash, stays red.
  retry=$(python3 scripts/sanitizers/tracer_crash_retry.py "$JUNIT") || exit 1
  echo "test-sanitize: LeakSanitizer's tracer crashed (no leak report) in $retry: rerunning once"
  ctest --test-dir "$BUILD_DIR" --output-on-failure -R "$retry"
fi
