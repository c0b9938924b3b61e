#!/usr/bin/env bash
# Installs the Debian 12 packages flexstereo builds, tests and runs with. Idempotent: packages already
# present are skipped, so a second run costs a dpkg query and nothing else.
#   scripts/install-deps.sh [--build-only]   --build-only: what compiling `flexstereo` needs (the image's
#                                            build stage, docker/Dockerfile), no test tools
set -euo pipefail

BUILD_PACKAGES=(
  build-essential cmake ninja-build pkg-config ccache
  libfastrtps-dev libfastcdr-dev fastddsgen
  libeigen3-dev libopencv-dev libopengv-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev
  libwebsocketpp-dev libboost-system-dev libasio-dev libssl-dev libzstd-dev liblz4-dev libtinyxml2-dev
  libpng-dev libturbojpeg0-dev libtiff-dev zlib1g-dev
)
PACKAGES=("${BUILD_PACKAGES[@]}"
  git fastdds-tools libopencv-contrib-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  cyclonedds-dev cyclonedds-tools libcycloneddsidl0
  python3-numpy python3-matplotlib
  openssl iproute2
  podman runc iptables tshark
  mmdebstrap podman-compose
  clang libclang-rt-14-dev llvm
)
case ${1:-} in
  --build-only) PACKAGES=("${BUILD_PACKAGES[@]}") ;;
  "") ;;
  *) echo "install-deps: unknown option '$1'" >&2; exit 2 ;;
esac

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
