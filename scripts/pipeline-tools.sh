# Sourced by scripts/bench-pipeline.sh and scripts/soak.sh (from the repository root, BUILD_DIR set):
# builds the CLI and the pipeline tracer unless SKIP_BUILD=1, and sets FS and TRACE to them.
if [ "${SKIP_BUILD:-0}" != 1 ]; then
  ./scripts/install-deps.sh
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$BUILD_DIR" -j"$(nproc)" --target flexstereo pipeline_trace
fi
FS="$BUILD_DIR/bin/flexstereo"
[ -x "$FS" ] || FS="$BUILD_DIR/components/cli/flexstereo"
TRACE="$BUILD_DIR/tests/integration/pipeline_trace"
