#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz) in the sanitized tree (scripts/sanitized-build.sh: clang, ASan +
# UBSan + coverage, build-sanitize, shared with the sanitize suite), replays the inputs
# that once failed (tests/fuzz/regressions/<target>), then fuzzes each target for FUZZ_SECONDS (default
# 25) from its committed corpus (tests/fuzz/corpus/<target>). Fails on any crash,
# sanitizer report, leak or error that does not name its input; the reproducer is left in
# build-sanitize/fuzz-findings/<target>/ (re-run: build-sanitize/tests/fuzz/<target> <file>).
# Usage: scripts/test-fuzz.sh [target...]   env: FUZZ_SECONDS, BUILD_DIR (build-sanitize), JOBS (2)
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
export BUILD_DIR=${BUILD_DIR:-build-sanitize}
SECONDS_EACH=${FUZZ_SECONDS:-25}
# FUZZ_SKIP: targets left out of the default run (e.g. while an open finding is being fixed).
FUZZ_SKIP=${FUZZ_SKIP-}
TARGETS=("$@")
if [ ${#TARGETS[@]} -eq 0 ]; then
  for t in fuzz_config fuzz_dataset fuzz_cdr fuzz_qos fuzz_mcap; do
    [[ " $FUZZ_SKIP " == *" $t "* ]] && echo "test-fuzz: skipping $t (FUZZ_SKIP)" || TARGETS+=("$t")
  done
fi
./scripts/sanitized-build.sh "${TARGETS[@]}"

export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:allocator_may_return_null=1"
export LSAN_OPTIONS="suppressions=$ROOT/scripts/sanitizers/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$ROOT/scripts/sanitizers/ubsan.supp"
failed=()
for t in "${TARGETS[@]}"; do
  corpus="$ROOT/tests/fuzz/corpus/$t"
  work="$BUILD_DIR/fuzz-corpus/$t"        # new inputs found in this run (not committed)
  findings="$BUILD_DIR/fuzz-findings/$t"
  mkdir -p "$work" "$findings"
  # Inputs that once failed (tests/fuzz/regressions/<target>) must pass before any new fuzzing.
  regressions=("$ROOT/tests/fuzz/regressions/$t"/*)
  if [ -e "${regressions[0]}" ] && ! "$BUILD_DIR/tests/fuzz/$t" "${regressions[@]}" >"$findings/regressions.txt" 2>&1; then
    echo "test-fuzz: $t FAILED on a regression input (see $findings/regressions.txt)"
    grep -m3 -E "ERROR|error does not name|runtime error|terminate" "$findings/regressions.txt" || true
    failed+=("$t")
    continue
  fi
  # -rss_limit_mb / -malloc_limit_mb: a length field asking for gigabytes is a finding, not an OOM of CI.
  if "$BUILD_DIR/tests/fuzz/$t" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 \
      -malloc_limit_mb=1024 -max_len=65536 -print_final_stats=1 -artifact_prefix="$findings/" \
      "$work" "$corpus" >"$findings/log.txt" 2>&1; then
    echo "test-fuzz: $t ok ($(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$findings/log.txt" | grep -o '[0-9]*$') runs)"
  else
    echo "test-fuzz: $t FAILED; reproducer and log in $findings/"
    grep -m3 -E "ERROR|error does not name|runtime error|terminate" "$findings/log.txt" || tail -20 "$findings/log.txt"
    failed+=("$t")
  fi
done
[ ${#failed[@]} -eq 0 ] || { echo "test-fuzz: failed: ${failed[*]}"; exit 1; }
