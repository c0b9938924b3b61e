# Sourced by the scripts that run the pipeline (from the repository root, BUILD_DIR set): builds the CLI
# and the pipeline tracer unless SKIP_BUILD=1, sets FS and TRACE to them, and defines calibration_prior.
if [ "${SKIP_BUILD:-0}" != 1 ]; then
  ./scripts/install-deps.sh
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$BUILD_DIR" -j"$(nproc)" --target flexstereo pipeline_trace
fi
FS="$BUILD_DIR/bin/flexstereo"
[ -x "$FS" ] || FS="$BUILD_DIR/components/cli/flexstereo"
TRACE="$BUILD_DIR/tests/integration/pipeline_trace"

# calibration_prior OUT: the wing prior every evaluation uses, OUT/prior.yaml, identified from a separate
# calm calibration flight (seed 7, 120 s, IMU + ground truth only, no scenario), so no evaluated
# flight's ground truth is ever seen.
calibration_prior() {
  rm -rf "$1/calibration"
  "$FS" sim --out "$1/calibration" --duration 120 --seed 7 --no-images
  "$FS" calib --dataset "$1/calibration" --out "$1/prior.yaml" --config bringup/params/calib.yaml
}
