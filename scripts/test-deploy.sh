#!/usr/bin/env bash
# Networked-deployment suite (docs/deployment.md): the images users run, started the way users start
# them. It builds flexstereo-onboard and flexstereo-ground from the build tree (scripts/build-images.sh:
# base images from Debian packages, no registry, cached layers), saves them with `podman save` and
# loads them as the other machine would, then runs docker/compose.yaml with Debian's podman-compose
# (docker/podman-compose.sh) on network namespaces this script creates: one per machine (onboard,
# ground station) on a bridge 10.213.7.0/24 inside a namespace of its own, so nothing touches the host
# network. Bringup YAML, QoS XML and certificates are mounted as the compose file says. Every check is
# on what the ground actually receives (tests/deploy/ground_probe, run from the build tree):
#   I  images: `--help` in each (and in A: non-root, read-only root filesystem, healthchecks healthy);
#   A  simple discovery: estimates, previews, summaries, prior reach the ground; the ground station's
#      MCAP recording (its volume) holds them; then 20 % random loss both ways on the ground's link
#      (iptables statistic): onboard rates unchanged, every reliable estimate arrives with bounded
#      latency, previews still arrive (whole); then depth and estimation processes killed: the others
#      keep publishing, each recovers within 2 s (the target; measured p50/max with --kills N), a late joiner
#      gets the prior;
#   B  Discovery Server on the ground station (the two-machine guide's commands, multicast dropped by
#      iptables): same data arrives; without the server nothing is discovered;
#   C  DDS-Security: the authenticated ground reads the topics and is denied the raw image pairs; an
#      unauthenticated participant and one with a foreign CA's certificate get nothing; the captured
#      link (tshark) has no plaintext topic names, type names or JPEG data (same check on A's capture
#      finds them).
#   scripts/test-deploy.sh [--flexstereo BIN --probe BIN] [--keep] [--only A|B|C] [--kills N]
# --kills N: kill -9 depth and estimation N times each in A (default 1) and report recovery p50/max.
# Without --flexstereo/--probe it builds both in ${BUILD_DIR:-build} (scripts/test.sh's deploy suite).
# Needs root (exit 77 = skipped otherwise); podman, podman-compose, mmdebstrap, runc, iptables, tshark
# from scripts/install-deps.sh.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
FLEX="" PROBE="" KEEP=0 ONLY="" KILLS=1
while [ $# -gt 0 ]; do
  case $1 in
    --flexstereo) FLEX=$2; shift 2 ;;
    --probe) PROBE=$2; shift 2 ;;
    --keep) KEEP=1; shift ;;
    --only) ONLY=$2; shift 2 ;;
    --kills) KILLS=$2; shift 2 ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) echo "test-deploy: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[ "$(id -u)" -eq 0 ] || { echo "test-deploy: SKIPPED (needs root for network namespaces)"; exit 77; }
if [ -z "$FLEX$PROBE" ]; then
  B=${BUILD_DIR:-$ROOT/build}
  [ -f "$B/build.ninja" ] || cmake -S "$ROOT" -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$B" -j"$(nproc)" --target flexstereo deploy_ground_probe >/dev/null
  FLEX=$B/bin/flexstereo PROBE=$B/tests/deploy/deploy_ground_probe
fi
for b in "$FLEX" "$PROBE"; do [ -x "$b" ] || { echo "test-deploy: give --flexstereo and --probe executables" >&2; exit 2; }; done
for t in podman podman-compose mmdebstrap runc iptables tshark openssl ip nsenter python3; do
  command -v $t >/dev/null || { echo "test-deploy: $t missing (scripts/install-deps.sh)" >&2; exit 1; }
done
FLEX=$(readlink -f "$FLEX"); PROBE=$(readlink -f "$PROBE")
BUILD=$(dirname "$(dirname "$FLEX")")   # build tree: the binaries find their libraries there (RPATH)
ANALYZE="python3 $ROOT/tests/deploy/analyze.py"
RECOVERY_S=2.0   # asserted bound on restart recovery, the target (docs/deployment.md: measured p50 and max)
MAX_IMAGE_MB=250 # asserted bound on each runtime image (docs/deployment.md)

ID="fsd$$"
WORK=$(mktemp -d "/tmp/flexstereo-deploy.XXXXXX")
NETNS=() CTRS=() FAILS=0 CHECKS=0
SUBNET=10.213.7
declare -A IP=([ob]=$SUBNET.1 [gs]=$SUBNET.2)
TAG=$ID   # this run's image tag: concurrent runs (other trees) keep their own images
ULIMITS=(--ulimit nofile=20000:20000 --ulimit nproc=4096:4096)

cleanup() {
  set +e
  for c in "${CTRS[@]}"; do
    [ -f "$WORK/${c#$ID-}.log" ] || podman logs "$c" >"$WORK/${c#$ID-}.log" 2>&1
    podman rm -f -t 0 "$c" >/dev/null 2>&1
  done
  remove_run "$ID"
  [ $KEEP -eq 1 ] && echo "test-deploy: kept $WORK" || rm -rf "$WORK"
}
# remove_run ID: the volumes, networks (podman-compose makes an unused <project>_default), image tags
# and namespaces of run ID.
remove_run() {
  local v
  for v in $(podman volume ls -q | grep "^$1-"); do podman volume rm -f "$v" >/dev/null 2>&1; done
  for v in $(podman network ls --format '{{.Name}}' | grep "^$1-"); do podman network rm -f "$v" >/dev/null 2>&1; done
  for v in flexstereo-onboard flexstereo-ground; do podman untag "$v:$1" >/dev/null 2>&1; done
  for v in $(ip netns list | awk '{print $1}' | grep "^$1-"); do ip netns del "$v" 2>/dev/null; done
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# What an earlier run that was killed left behind (its pid is gone).
for c in $(podman ps -a --format '{{.Names}}' | grep -E '^fsd[0-9]+-' || true); do
  pid=${c#fsd}; pid=${pid%%-*}
  kill -0 "$pid" 2>/dev/null || podman rm -f -t 0 "$c" >/dev/null 2>&1 || true
done
for old in $( { ip netns list | awk '{print $1}'; podman volume ls -q; podman images --format '{{.Tag}}'; } | grep -oE '^fsd[0-9]+' | sort -u); do
  kill -0 "${old#fsd}" 2>/dev/null || remove_run "$old"
done

check() {  # check NAME CMD... : runs an assertion, counts it, never aborts the suite
  local name=$1; shift
  CHECKS=$((CHECKS + 1))
  if "$@" >"$WORK/check.log" 2>&1; then echo "  ok   $name: $(tail -1 "$WORK/check.log")"
  else FAILS=$((FAILS + 1)); echo "  FAIL $name"; sed 's/^/       /' "$WORK/check.log"; fi
}

T0=$(date +%s)
echo "test-deploy: work dir $WORK"
# --- images: built from the build tree (no compile), saved and loaded as onto another machine ---
"$ROOT/scripts/build-images.sh" --build-dir "$BUILD" --tag "$TAG" | sed 's/^/  /'
podman save -m -o "$WORK/images.tar" "flexstereo-onboard:$TAG" "flexstereo-ground:$TAG" 2>/dev/null
podman load -q -i "$WORK/images.tar" >/dev/null && rm -f "$WORK/images.tar"
echo "  images built, saved and loaded in $(( $(date +%s) - T0 )) s"

# --- network: a bridge in its own namespace, one veth per machine (eth0 inside the machine's namespace) ---
ip netns add "$ID-link"; NETNS+=("$ID-link")
ip -n "$ID-link" link add br0 type bridge
ip -n "$ID-link" link set br0 up
for node in ob gs; do
  ns="$ID-$node"; ip netns add "$ns"; NETNS+=("$ns")
  ip link add "$ID$node" type veth peer name eth0 netns "$ns"
  ip link set "$ID$node" netns "$ID-link"
  ip -n "$ID-link" link set "$ID$node" master br0 up
  ip -n "$ns" addr add "${IP[$node]}/24" dev eth0
  ip -n "$ns" link set eth0 up
  ip -n "$ns" link set lo up
  ip -n "$ns" route add 224.0.0.0/4 dev eth0   # SPDP multicast leaves through the link
done
onns() { local node=$1; shift; nsenter --net="/run/netns/$ID-$node" "$@"; }   # run on machine NODE

# --- the product: docker/compose.yaml's services, one compose project per machine and scenario ---
# compose NODE PROJECT [VAR=VALUE...] -- ARGS...: docker/podman-compose.sh on machine NODE. Defaults:
# this run's images, multicast discovery (no server), the test security set.
compose() {
  local node=$1 project=$ID-$2; shift 2
  local envs=()
  while [ "$1" != "--" ]; do envs+=("$1"); shift; done
  shift
  env FLEXSTEREO_ONBOARD_IMAGE="flexstereo-onboard:$TAG" FLEXSTEREO_GROUND_IMAGE="flexstereo-ground:$TAG" \
    FLEXSTEREO_DISCOVERY_SERVER= FLEXSTEREO_SECURITY_DIR="$WORK/sec" "${envs[@]}" \
    nsenter --net="/run/netns/$ID-$node" "$ROOT/docker/podman-compose.sh" -p "$project" \
    -f "$ROOT/docker/compose.yaml" -f "$ROOT/tests/deploy/compose.test.yaml" "$@" >>"$WORK/compose.log" 2>&1
}
# up NODE PROJECT SERVICES [VAR=VALUE...]: `up -d` of SERVICES (comma-separated; containers
# $ID-PROJECT_SERVICE_1, logs in WORK/PROJECT_SERVICE_1.log)
up() {
  local node=$1 p=$2 svcs=$3; shift 3
  compose "$node" "$p" "$@" -- up -d ${svcs//,/ }
  for s in ${svcs//,/ }; do CTRS+=("$ID-${p}_${s}_1"); done
}
svc() { echo "$ID-${1}_${2}_1"; }   # svc PROJECT SERVICE: its container
stop_svc() { podman stop -t 5 "$1" >/dev/null 2>&1 || true; podman logs "$1" >"$WORK/${1#$ID-}.log" 2>&1 || true; podman rm -f "$1" >/dev/null 2>&1 || true; }

# --- the test instrument: the ground probe from the build tree, over a minimal rootfs (host /usr) ---
make_rootfs() {
  local r=$WORK/rootfs-$1
  mkdir -p "$r"/{usr,etc,proc,sys,dev,tmp,run,var/tmp}
  for d in bin sbin lib lib64; do ln -sfn usr/$d "$r/$d"; done
  cp /etc/ld.so.cache "$r/etc/"
  printf 'root:x:0:0:root:/tmp:/bin/sh\n' >"$r/etc/passwd"; printf 'root:x:0:\n' >"$r/etc/group"
  echo "$r"
}
# probe NAME NODE SECONDS PARTICIPANT TOPICS [--sec DIR] [-e VAR=...]...: WORK/NAME.csv per sample,
# WORK/NAME.json summary
probe() {
  local n=$1 node=$2 secs=$3 profile=$4 topics=$5; shift 5
  local args=()
  while [ $# -gt 0 ]; do
    case $1 in
      --sec) args+=(-v "$2:/etc/flexstereo/security:ro"); shift 2 ;;
      -e) args+=(-e "$2"); shift 2 ;;
    esac
  done
  CTRS+=("$ID-$n")
  # Options must precede --rootfs DIR: podman reads everything after it as the command.
  podman --runtime runc run --name "$ID-$n" --network "ns:/run/netns/$ID-$node" "${ULIMITS[@]}" --shm-size 64m \
    -v /usr:/usr:ro -v /etc/alternatives:/etc/alternatives:ro -v "$ROOT:$ROOT:ro" -v "$BUILD:$BUILD:ro" -v "$WORK:$WORK" \
    -e HOME=/tmp -e ROS_DOMAIN_ID=0 "${args[@]}" --rootfs "$(make_rootfs "$n")" \
    "$PROBE" --qos "$ROOT/bringup/qos/flexstereo_qos.xml" --qos "$ROOT/bringup/qos/telemetry_qos.xml" \
    --qos "$ROOT/bringup/qos/secure_qos.xml" --participant "$profile" --duration "$secs" --topics "$topics" \
    --out "$WORK/$n.csv" >"$WORK/$n.json" 2>"$WORK/$n.err" || true
  podman rm "$ID-$n" >/dev/null 2>&1 || true
}
loss() { ip netns exec "$ID-gs" iptables "$1" INPUT -m statistic --mode random --probability 0.2 -j DROP
         ip netns exec "$ID-gs" iptables "$1" OUTPUT -m statistic --mode random --probability 0.2 -j DROP; }
now_ns() { date +%s%N; }
# kill_process CTR PROCESS: kill -9 the launcher's child running PROCESS (found by its exact argv, killed
# by pid); prints the time of the kill (ns), measured after it, in the container.
kill_process() {
  podman exec "$1" sh -c 'for p in /proc/[0-9]*; do tr "\0" " " <$p/cmdline 2>/dev/null | grep -qE -- "--process '"$2"'( |\$)" && kill -9 ${p#/proc/} && date +%s%N; done; true' | tail -1
}
capture() { ip netns exec "$ID-gs" dumpcap -q -i eth0 -a "duration:$2" -w "$WORK/$1.pcapng" >/dev/null 2>&1; }
# The images' own healthcheck, run where the container's network is (podman exec joins the caller's
# network namespace when the container uses the host's).
healthy() { local node=$1; shift; for c in "$@"; do onns "$node" podman healthcheck run "$c" || return 1; done; echo "healthy: ${*#$ID-}"; }
images_help() {
  for t in onboard ground; do
    podman run --rm "${ULIMITS[@]}" --entrypoint flexstereo "flexstereo-$t:$TAG" --help | grep -q "^Usage:" || return 1
  done
  echo "flexstereo --help runs in both images"
}
images_small() {  # each runtime image within MAX_IMAGE_MB (it must fit an onboard computer's storage)
  local sizes="" t mb
  for t in onboard ground; do
    mb=$(podman image inspect -f '{{.Size}}' "flexstereo-$t:$TAG" | awk '{printf "%.0f", $1 / 1e6}')
    sizes="$sizes $t $mb MB"
    [ "$mb" -le "$MAX_IMAGE_MB" ] || { echo "flexstereo-$t is $mb MB (> $MAX_IMAGE_MB MB)"; return 1; }
  done
  echo "${sizes# } (limit $MAX_IMAGE_MB MB)"
}
locked_down() {  # every CTR: unprivileged user, read-only root filesystem
  for c in "$@"; do
    [ "$(podman exec "$c" id -u)" = 10001 ] || { echo "$c runs as $(podman exec "$c" id -u)"; return 1; }
    [ "$(podman inspect -f '{{.HostConfig.ReadonlyRootfs}}' "$c")" = true ] || { echo "$c: root filesystem writable"; return 1; }
    ! podman exec "$c" touch /opt/flexstereo/x 2>/dev/null || { echo "$c: wrote to /opt"; return 1; }
  done
  echo "uid 10001, read-only root: ${*#$ID-}"
}

"$ROOT/scripts/make-test-ca.sh" "$WORK/sec" >/dev/null
"$ROOT/scripts/make-test-ca.sh" "$WORK/rogue" --ca-name "rogue CA" >/dev/null
# The images run as uid 10001: their identity keys must be readable by it (docs/deployment.md).
chown 10001 "$WORK"/sec/*.key.pem "$WORK"/rogue/*.key.pem
check "I images start with --help" images_help
check "I images within the size limit" images_small

if [ -z "$ONLY" ] || [ "$ONLY" = A ]; then
  echo "A: simple discovery, 20 % loss, restarts"
  up ob A-ob onboard
  up gs A-gs ground
  OB=$(svc A-ob onboard) GS=$(svc A-gs ground)
  # Ground probe over the link, onboard probe (no loss) next to the stack for the onboard rates.
  capture A-plain 10 &   # from the start: discovery (SEDP) included
  P3=$!
  PROBE_S=$((46 + 13 * KILLS))   # a kill round takes 10 s of sleeps and ~2 s of podman exec
  probe A-gs gs $PROBE_S flexstereo_ground baseline,summary,preview,prior,diagnostics &
  P1=$!
  probe A-ob ob $PROBE_S flexstereo_ground baseline,summary &
  P2=$!
  sleep 16; L0=$(now_ns); loss -A; sleep 16; loss -D; L1=$(now_ns)
  check "A containers: unprivileged, read-only root" locked_down "$OB" "$GS"
  check "A healthchecks (flexstereo health over /diagnostics)" healthy ob "$OB"
  check "A ground station's healthcheck" healthy gs "$GS"
  # An empty kill time (process not found) becomes 0: the recovery checks then fail, the suite goes on.
  KD=() KE=()
  for ((k = 0; k < KILLS; k++)); do
    sleep 2; K=$(kill_process "$OB" depth); KD+=("${K:-0}")
    sleep 3; K=$(kill_process "$OB" estimation); KE+=("${K:-0}")
    sleep 5
  done
  K0=${KD[0]} K1=${KE[0]}
  probe A-late gs 4 flexstereo_ground prior
  wait $P1 $P2 $P3 || true
  stop_svc "$GS"; stop_svc "$OB"
  echo "  window: loss $(( (L1 - L0) / 1000000 )) ms; first kills at +$(( (K0 - L0) / 1000000 )) / +$(( (K1 - L0) / 1000000 )) ms"
  check "A ground receives estimates, summaries, previews, prior" $ANALYZE counts "$WORK/A-gs.csv" baseline=200 summary=10 preview=5 prior=1
  check "A ground station MCAP (its volume) holds the telemetry" $ANALYZE mcap "$FLEX" \
    "$(podman volume inspect -f '{{.Mountpoint}}' "$ID-A-gs_ground-data")/ground.mcap" /flexstereo/baseline /flexstereo/depth/preview/compressed /flexstereo/prior
  check "A plain capture shows topic names and JPEG (control)" $ANALYZE plaintext "$WORK/A-plain.pcapng" --expect present
  check "A loss: onboard estimate rate unchanged" $ANALYZE rate "$WORK/A-ob.csv" baseline --window "$L0" "$L1" --baseline-window $((L0 - 10000000000)) "$L0" --min-ratio 0.9
  check "A loss: every reliable estimate reaches the ground" $ANALYZE delivered "$WORK/A-ob.csv" "$WORK/A-gs.csv" baseline --window "$L0" "$L1" --min-fraction 0.98
  check "A loss: estimate latency bounded" $ANALYZE latency "$WORK/A-gs.csv" baseline --window "$L0" "$L1" --p50-max-ms 60 --p99-max-ms 400
  check "A previews within the flow controller's 1 MB/s, none dropped" $ANALYZE capped "$WORK/A-gs.csv" preview summary --window $((L0 - 10000000000)) "$L0" --max-bytes-per-s 1000000 --min-fraction 0.9
  check "A loss: previews degrade, still arrive" $ANALYZE counts "$WORK/A-gs.csv" preview=3 --window "$L0" "$L1"
  check "A depth killed: estimates keep flowing" $ANALYZE gap "$WORK/A-gs.csv" baseline --window "$K0" $((K0 + 3000000000)) --max-gap-s 1.0
  check "A depth killed: summaries recover" $ANALYZE recovery "$WORK/A-gs.csv" summary --after "${KD[@]}" --max-s "$RECOVERY_S"
  check "A estimation killed: depth keeps running (its diagnostics)" $ANALYZE counts "$WORK/A-gs.csv" diag:/flexstereo/depth=1 --window "$K1" $((K1 + 2000000000))
  check "A estimation killed: estimates recover (prior re-read)" $ANALYZE recovery "$WORK/A-gs.csv" baseline --after "${KE[@]}" --max-s "$RECOVERY_S"
  check "A late-joining ground gets the latched prior" $ANALYZE counts "$WORK/A-late.csv" prior=1
fi

if [ -z "$ONLY" ] || [ "$ONLY" = B ]; then
  echo "B: Discovery Server on the ground station, no multicast"
  for node in ob gs; do ip netns exec "$ID-$node" iptables -A OUTPUT -d 224.0.0.0/4 -j DROP; done
  # docs/deployment.md, two machines: the ground station runs the server, both sides name it.
  DS=${IP[gs]}:11811
  up gs B-gs discovery,ground FLEXSTEREO_DISCOVERY_ADDRESS="${IP[gs]}" FLEXSTEREO_DISCOVERY_SERVER="$DS"
  up ob B-ob onboard FLEXSTEREO_DISCOVERY_SERVER="$DS"
  probe B-gs gs 25 flexstereo_ground baseline,summary,preview,prior -e "ROS_DISCOVERY_SERVER=$DS"
  probe B-nods gs 6 flexstereo_ground baseline,prior
  check "B ground station's healthcheck through the server" healthy gs "$(svc B-gs ground)"
  for c in "$(svc B-ob onboard)" "$(svc B-gs ground)" "$(svc B-gs discovery)"; do stop_svc "$c"; done
  for node in ob gs; do ip netns exec "$ID-$node" iptables -D OUTPUT -d 224.0.0.0/4 -j DROP; done
  check "B ground receives through the Discovery Server" $ANALYZE counts "$WORK/B-gs.csv" baseline=100 summary=5 preview=3 prior=1
  check "B without the server (multicast dropped) nothing is discovered" $ANALYZE counts "$WORK/B-nods.csv" baseline=0 prior=0 --exact
fi

if [ -z "$ONLY" ] || [ "$ONLY" = C ]; then
  echo "C: DDS-Security"
  # The ground station up first, then the aircraft, whose stages start 0.5 s apart: the ground meets
  # one new secure participant at a time. A secure participant that discovers several at once can lose
  # a handshake in Fast DDS 2.9.1 (docs/deployment.md): started together, 1 in 10 to 6 in 9 runs lost a
  # topic; with the ground joining 3 s after the aircraft, 1 of 12.
  capture C-secure 14 &   # from the ground's start (its discovery and handshakes included)
  P2=$!
  probe C-gs gs 34 flexstereo_ground_secure baseline,summary,preview,prior,pair --sec "$WORK/sec" &
  P1=$!
  sleep 2
  up ob C-ob onboard ONBOARD_PARTICIPANT=flexstereo_link_secure
  wait $P2
  probe C-plain gs 10 flexstereo_ground baseline,summary,preview,prior
  probe C-rogue gs 10 flexstereo_ground_secure baseline,summary,preview,prior --sec "$WORK/rogue"
  wait $P1 || true
  check "C secure onboard healthcheck (authenticated)" healthy ob "$(svc C-ob onboard)"
  stop_svc "$(svc C-ob onboard)"
  check "C authenticated ground reads the telemetry" $ANALYZE counts "$WORK/C-gs.csv" baseline=100 summary=5 preview=3 prior=1
  check "C ground permissions deny the raw image pairs" $ANALYZE denied "$WORK/C-gs.json" pair
  check "C unauthenticated participant reads nothing" $ANALYZE counts "$WORK/C-plain.csv" baseline=0 summary=0 preview=0 prior=0 --exact
  check "C foreign-CA participant reads nothing" $ANALYZE counts "$WORK/C-rogue.csv" baseline=0 summary=0 preview=0 prior=0 --exact
  check "C secure capture has no plaintext" $ANALYZE plaintext "$WORK/C-secure.pcapng" --expect absent
fi

echo "test-deploy: $(( $(date +%s) - T0 )) s"
echo "test-deploy: $((CHECKS - FAILS)) passed, $FAILS failed"
[ $FAILS -eq 0 ]
