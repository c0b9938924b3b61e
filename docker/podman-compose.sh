#!/bin/sh
# podman-compose for docker/compose.yaml on Debian 12: runs podman-compose (1.0.3) with this script as
# its podman. That version adds `--net <project>_default --network-alias <service>` to every
# `podman run`, even to a service with `network_mode: host`, and podman then refuses the container
# ("cannot set multiple networks without bridge network mode"). Here those two options are dropped
# from a `run` or `create` that also has `--network host`; everything else goes to podman unchanged.
#   docker/podman-compose.sh -f docker/compose.yaml up -d      (same arguments as podman-compose)
# Docker users run `docker compose -f docker/compose.yaml ...` instead; newer podman-compose needs no shim.
set -eu
if [ -z "${FLEXSTEREO_PODMAN_SHIM:-}" ]; then
  FLEXSTEREO_PODMAN_SHIM=1 exec podman-compose --podman-path "$(readlink -f "$0")" "$@"
fi
case " $* " in
  *" run "*"--network host"*|*" create "*"--network host"*)
    n=$#
    while [ "$n" -gt 0 ]; do
      a=$1; shift; n=$((n - 1))
      case $a in
        --net|--network-alias) shift; n=$((n - 1)) ;;   # drop the option and its value
        *) set -- "$@" "$a" ;;
      esac
    done ;;
esac
exec podman "$@"
