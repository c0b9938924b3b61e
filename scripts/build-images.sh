#!/usr/bin/env bash
# Builds the flexstereo-onboard and flexstereo-ground images (docker/Dockerfile) from an existing build
# tree, without compiling: the base images from Debian packages (scripts/make-base-images.sh), the build
# tree's install (`cmake --install` into docker/prebuilt) and `podman build --build-arg
# FLEXSTEREO_INSTALL=prebuilt`. Layers are cached by podman, so a rebuild after a source change redoes
# only the layers from the binary on (seconds). scripts/test-deploy.sh builds its images this way.
#   scripts/build-images.sh [--build-dir DIR] [--tag TAG]     (defaults: ${BUILD_DIR:-build}, latest)
# The default user path builds from source instead (docker/Dockerfile's header, docs/deployment.md).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
B=${BUILD_DIR:-$ROOT/build} TAG=latest
while [ $# -gt 0 ]; do
  case $1 in
    --build-dir) B=$2; shift 2 ;;
    --tag) TAG=$2; shift 2 ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) echo "build-images: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[ -x "$B/bin/flexstereo" ] || { echo "build-images: no $B/bin/flexstereo (build the flexstereo target first)" >&2; exit 1; }
"$ROOT/scripts/make-base-images.sh"
rm -rf "$ROOT/docker/prebuilt"
cmake --install "$B" --prefix "$ROOT/docker/prebuilt" >/dev/null
for target in onboard ground; do
  nice -n 10 podman build --quiet --pull=never --format docker -f "$ROOT/docker/Dockerfile" \
    --build-arg FLEXSTEREO_INSTALL=prebuilt --target "$target" -t "flexstereo-$target:$TAG" "$ROOT" >/dev/null
  echo "build-images: flexstereo-$target:$TAG $(podman image inspect -f '{{.Size}}' "flexstereo-$target:$TAG" | awk '{printf "%.0f MB", $1 / 1e6}')"
done
