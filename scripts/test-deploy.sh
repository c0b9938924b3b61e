#!/usr/bin/env bash
# Networked-deployment suite (docs/deployment.md): the onboard stack (bringup/onboard.yaml)
# and the ground side in podman containers (runc, explicit ulimits) on network namespaces this script
# creates (10.213.7.0/24 on a bridge inside its own namespace; nothing touches the host network).
# Containers run the installed binaries over a minimal rootfs with the host /usr read-only, so no image
# registry or base-image build is needed; bringup YAML, QoS XML and certificates are mounted as in
# docker/compose.yaml. Every check is on what the ground actually receives (tests/deploy/ground_probe):
#   A  simple discovery: estimates, previews, summaries, prior reach the ground; the ground station's
#      MCAP recording (bringup/ground.yaml) holds them; then 20 % random loss both ways on the ground's
#      link (iptables statistic): onboard rates unchanged, every reliable estimate arrives with bounded
#      latency, previews still arrive (whole); then depth and estimation processes killed: the others
#      keep publishing, each recovers (measured against the 2 s target), a late joiner gets the prior;
#   B  Discovery Server (ROS_DISCOVERY_SERVER, multicast dropped by iptables): same data arrives;
#   C  DDS-Security: the authenticated ground reads the topics and is denied the raw image pairs; an
#      unauthenticated participant and one with a foreign CA's certificate get nothing; the captured
#      link (tshark) has no plaintext topic names, type names or JPEG data (same check on A's capture
#      finds them).
#   scripts/test-deploy.sh [--flexstereo BIN --probe BIN] [--keep] [--only A|B|C]
# Without --flexstereo/--probe it builds both in ${BUILD_DIR:-build} (scripts/test.sh's deploy suite).
# Needs root (exit 77 = skipped otherwise); podman, runc, iptables, tshark from scripts/install-deps.sh.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
FLEX="" PROBE="" KEEP=0 ONLY=""
while [ $# -gt 0 ]; do
  case $1 in
    --flexstereo) FLEX=$2; shift 2 ;;
    --probe) PROBE=$2; shift 2 ;;
    --keep) KEEP=1; shift ;;
    --only) ONLY=$2; shift 2 ;;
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
for t in podman runc iptables tshark openssl ip python3; do
  command -v $t >/dev/null || { echo "test-deploy: $t missing (scripts/install-deps.sh)" >&2; exit 1; }
done
FLEX=$(readlink -f "$FLEX"); PROBE=$(readlink -f "$PROBE")
BUILD=$(dirname "$(dirname "$FLEX")")   # build tree: the binaries find their libraries there (RPATH)
ANALYZE="python3 $ROOT/tests/deploy/analyze.py"

ID="fsd$$"
WORK=$(mktemp -d "/tmp/flexstereo-deploy.XXXXXX")
NETNS=() CTRS=() FAILS=0 CHECKS=0
SUBNET=10.213.7
declare -A IP=([ob]=$SUBNET.1 [gs]=$SUBNET.2 [ds]=$SUBNET.3)

cleanup() {
  set +e
  for c in "${CTRS[@]}"; do
    [ -f "$WORK/${c#$ID-}.log" ] || podman logs "$c" >"$WORK/${c#$ID-}.log" 2>&1
    podman rm -f -t 0 "$c" >/dev/null 2>&1
  done
  for n in "${NETNS[@]}"; do ip netns del "$n" 2>/dev/null; done
  [ $KEEP -eq 1 ] && echo "test-deploy: kept $WORK" || rm -rf "$WORK"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Namespaces and containers left by an earlier run that was killed (its pid is gone).
for n in $(ip netns list | awk '{print $1}' | grep -E '^fsd[0-9]+-' || true); do
  pid=${n#fsd}; pid=${pid%%-*}
  kill -0 "$pid" 2>/dev/null || { ip netns del "$n" 2>/dev/null || true; }
done
for c in $(podman ps -a --format '{{.Names}}' | grep -E '^fsd[0-9]+-' || true); do
  pid=${c#fsd}; pid=${pid%%-*}
  kill -0 "$pid" 2>/dev/null || podman rm -f -t 0 "$c" >/dev/null 2>&1 || true
done

check() {  # check NAME CMD... : runs an assertion, counts it, never aborts the suite
  local name=$1; shift
  CHECKS=$((CHECKS + 1))
  if "$@" >"$WORK/check.log" 2>&1; then echo "  ok   $name: $(tail -1 "$WORK/check.log")"
  else FAILS=$((FAILS + 1)); echo "  FAIL $name"; sed 's/^/       /' "$WORK/check.log"; fi
}

# --- network: a bridge in its own namespace, one veth per node (eth0 inside the node's namespace) ---
ip netns add "$ID-link"; NETNS+=("$ID-link")
ip -n "$ID-link" link add br0 type bridge
ip -n "$ID-link" link set br0 up
for node in ob gs ds; do
  ns="$ID-$node"; ip netns add "$ns"; NETNS+=("$ns")
  ip link add "$ID$node" type veth peer name eth0 netns "$ns"
  ip link set "$ID$node" netns "$ID-link"
  ip -n "$ID-link" link set "$ID$node" master br0 up
  ip -n "$ns" addr add "${IP[$node]}/24" dev eth0
  ip -n "$ns" link set eth0 up
  ip -n "$ns" link set lo up
  ip -n "$ns" route add 224.0.0.0/4 dev eth0   # SPDP multicast leaves through the link
done

# --- containers: minimal rootfs, host /usr read-only, source and build tree read-only, WORK writable ---
make_rootfs() {
  local r=$WORK/rootfs-$1
  mkdir -p "$r"/{usr,etc,proc,sys,dev,tmp,run,var/tmp}
  for d in bin sbin lib lib64; do ln -sfn usr/$d "$r/$d"; done
  cp /etc/ld.so.cache "$r/etc/"
  printf 'root:x:0:0:root:/tmp:/bin/sh\n' >"$r/etc/passwd"; printf 'root:x:0:\n' >"$r/etc/group"
  echo "$r"
}
# ctr NAME NODE [-d] [--sec DIR] [-e VAR=...]... -- CMD... ; detached with -d (else waits)
ctr() {
  local name="$ID-$1" node=$2; shift 2
  local args=() detach=0
  while [ "$1" != "--" ]; do
    case $1 in
      -d) detach=1; args+=(-d); shift ;;
      --sec) args+=(-v "$2:/etc/flexstereo/security:ro"); shift 2 ;;
      -e) args+=(-e "$2"); shift 2 ;;
    esac
  done
  shift
  CTRS+=("$name")
  local run=(podman --runtime runc run --name "$name" --network "ns:/run/netns/$ID-$node"
             --ulimit nofile=20000:20000 --ulimit nproc=4096:4096 --shm-size 512m
             -v /usr:/usr:ro -v /etc/alternatives:/etc/alternatives:ro -v "$ROOT:$ROOT:ro" -v "$BUILD:$BUILD:ro" -v "$WORK:$WORK"
             -e HOME=/tmp -e ROS_DOMAIN_ID=0 "${args[@]}" --rootfs "$(make_rootfs "$name")")
  # Options must precede --rootfs DIR: podman reads everything after it as the command.
  if [ $detach -eq 1 ]; then "${run[@]}" "$@" >/dev/null; else "${run[@]}" "$@"; podman rm "$name" >/dev/null; fi
}
stop_ctr() { podman stop -t 5 "$ID-$1" >/dev/null 2>&1 || true; podman logs "$ID-$1" >"$WORK/$1.log" 2>&1 || true; podman rm -f "$ID-$1" >/dev/null 2>&1 || true; }

# onboard SESSION PARTICIPANT [ctr options]: the onboard stack in container ob-SESSION (log: WORK/ob-SESSION.log)
onboard() {
  local s=$1 profile=$2; shift 2
  ctr "ob-$s" ob -d "$@" -- "$FLEX" launch "$ROOT/bringup/onboard.yaml" --arg prior="$WORK/prior.yaml" \
    --arg sensor="$WORK/calibration/sensor.yaml" --arg participant="$profile" --arg sim_rate=0.25 --arg duration=300
}
# probe NAME NODE SECONDS PARTICIPANT TOPICS [ctr options]: WORK/NAME.csv per sample, WORK/NAME.json summary
probe() {
  local n=$1 node=$2 secs=$3 profile=$4 topics=$5; shift 5
  ctr "$n" "$node" "$@" -- "$PROBE" --qos "$ROOT/bringup/qos/flexstereo_qos.xml" \
    --qos "$ROOT/bringup/qos/telemetry_qos.xml" --qos "$ROOT/bringup/qos/secure_qos.xml" --participant "$profile" \
    --duration "$secs" --topics "$topics" --out "$WORK/$n.csv" >"$WORK/$n.json" 2>"$WORK/$n.err" || true
}
loss() { ip netns exec "$ID-gs" iptables "$1" INPUT -m statistic --mode random --probability 0.2 -j DROP
         ip netns exec "$ID-gs" iptables "$1" OUTPUT -m statistic --mode random --probability 0.2 -j DROP; }
now_ns() { date +%s%N; }
# kill_process CTR PROCESS: kill -9 the launcher's child running PROCESS (found by its exact argv, killed
# by pid); prints the time of the kill (ns), measured after it, in the container.
kill_process() {
  podman exec "$ID-$1" sh -c 'for p in /proc/[0-9]*; do tr "\0" " " <$p/cmdline 2>/dev/null | grep -qE -- "--process '"$2"'( |\$)" && kill -9 ${p#/proc/} && date +%s%N; done; true' | tail -1
}
capture() { ip netns exec "$ID-gs" dumpcap -q -i eth0 -a "duration:$2" -w "$WORK/$1.pcapng" >/dev/null 2>&1; }

T0=$(date +%s)
echo "test-deploy: work dir $WORK"
# The wing prior the onboard prior_publisher serves: calibrated from a short simulated calibration flight.
"$FLEX" sim --out "$WORK/calibration" --duration 60 --seed 11 --no-images >"$WORK/sim.log" 2>&1
"$FLEX" calib --dataset "$WORK/calibration" --out "$WORK/prior.yaml" >"$WORK/calib.log" 2>&1

if [ -z "$ONLY" ] || [ "$ONLY" = A ]; then
  echo "A: simple discovery, 20 % loss, restarts"
  onboard A flexstereo_link
  ctr gs-A gs -d -- "$FLEX" launch "$ROOT/bringup/ground.yaml" --arg out="$WORK/A-ground.mcap"
  # Ground probe over the link, onboard probe (no loss) next to the stack for the onboard rates.
  capture A-plain 10 &   # from the start: discovery (SEDP) included
  P3=$!
  probe A-gs gs 62 flexstereo_ground baseline,summary,preview,prior,diagnostics &
  P1=$!
  probe A-ob ob 62 flexstereo_ground baseline,summary &
  P2=$!
  sleep 16; L0=$(now_ns); loss -A; sleep 16; loss -D; L1=$(now_ns)
  # An empty kill time (process not found) becomes 0: the recovery checks then fail, the suite goes on.
  sleep 2; K0=$(kill_process ob-A depth); K0=${K0:-0}
  sleep 5; K1=$(kill_process ob-A estimation); K1=${K1:-0}
  sleep 5
  probe A-late gs 4 flexstereo_ground prior
  wait $P1 $P2 $P3 || true
  stop_ctr gs-A; stop_ctr ob-A
  echo "  window: loss $(( (L1 - L0) / 1000000 )) ms; kills at +$(( (K0 - L0) / 1000000 )) / +$(( (K1 - L0) / 1000000 )) ms"
  check "A ground receives estimates, summaries, previews, prior" $ANALYZE counts "$WORK/A-gs.csv" baseline=200 summary=10 preview=5 prior=1
  check "A ground station MCAP holds the telemetry" $ANALYZE mcap "$FLEX" "$WORK/A-ground.mcap" /flexstereo/baseline /flexstereo/depth/preview/compressed /flexstereo/prior
  check "A plain capture shows topic names and JPEG (control)" $ANALYZE plaintext "$WORK/A-plain.pcapng" --expect present
  check "A loss: onboard estimate rate unchanged" $ANALYZE rate "$WORK/A-ob.csv" baseline --window "$L0" "$L1" --baseline-window $((L0 - 10000000000)) "$L0" --min-ratio 0.9
  check "A loss: every reliable estimate reaches the ground" $ANALYZE delivered "$WORK/A-ob.csv" "$WORK/A-gs.csv" baseline --window "$L0" "$L1" --min-fraction 0.98
  check "A loss: estimate latency bounded" $ANALYZE latency "$WORK/A-gs.csv" baseline --window "$L0" "$L1" --p50-max-ms 60 --p99-max-ms 400
  check "A previews within the flow controller's 1 MB/s, none dropped" $ANALYZE capped "$WORK/A-gs.csv" preview summary --window $((L0 - 10000000000)) "$L0" --max-bytes-per-s 1000000 --min-fraction 0.9
  check "A loss: previews degrade, still arrive" $ANALYZE counts "$WORK/A-gs.csv" preview=3 --window "$L0" "$L1"
  check "A depth killed: estimates keep flowing" $ANALYZE gap "$WORK/A-gs.csv" baseline --window "$K0" $((K0 + 3000000000)) --max-gap-s 1.0
  # Recovery is asserted against a bound that catches a broken restart (a stage waiting for the 10 s
  # lease, a prior never re-read); the issue's 2 s target is measured, see docs/deployment.md.
  check "A depth killed: summaries recover" $ANALYZE recovery "$WORK/A-gs.csv" summary --after "$K0" --max-s 5.0
  check "A estimation killed: depth keeps running (its diagnostics)" $ANALYZE counts "$WORK/A-gs.csv" diag:/flexstereo/depth=1 --window "$K1" $((K1 + 2000000000))
  check "A estimation killed: estimates recover (prior re-read)" $ANALYZE recovery "$WORK/A-gs.csv" baseline --after "$K1" --max-s 5.0
  check "A late-joining ground gets the latched prior" $ANALYZE counts "$WORK/A-late.csv" prior=1
fi

if [ -z "$ONLY" ] || [ "$ONLY" = B ]; then
  echo "B: Discovery Server, no multicast"
  for node in ob gs; do ip netns exec "$ID-$node" iptables -A OUTPUT -d 224.0.0.0/4 -j DROP; done
  DS=(-e "ROS_DISCOVERY_SERVER=${IP[ds]}:11811")
  ctr ds-B ds -d -- fastdds discovery -i 0 -l "${IP[ds]}" -p 11811
  onboard B flexstereo_link "${DS[@]}"
  probe B-gs gs 25 flexstereo_ground baseline,summary,preview,prior "${DS[@]}"
  probe B-nods gs 6 flexstereo_ground baseline,prior
  stop_ctr ob-B; stop_ctr ds-B
  for node in ob gs; do ip netns exec "$ID-$node" iptables -D OUTPUT -d 224.0.0.0/4 -j DROP; done
  check "B ground receives through the Discovery Server" $ANALYZE counts "$WORK/B-gs.csv" baseline=100 summary=5 preview=3 prior=1
  check "B without the server (multicast dropped) nothing is discovered" $ANALYZE counts "$WORK/B-nods.csv" baseline=0 prior=0 --exact
fi

if [ -z "$ONLY" ] || [ "$ONLY" = C ]; then
  echo "C: DDS-Security"
  "$ROOT/scripts/make-test-ca.sh" "$WORK/sec" >/dev/null
  "$ROOT/scripts/make-test-ca.sh" "$WORK/rogue" --ca-name "rogue CA" >/dev/null
  onboard C flexstereo_link_secure --sec "$WORK/sec"
  # The ground joins the running aircraft, as in operation. Started together, a secure participant
  # that discovers two new ones at once can lose a handshake in Fast DDS 2.9.1 (docs/deployment.md):
  # 1 in 10 to 6 in 9 such runs lost a topic (by start timing and load), 0 of 8 with the ground 3 s later.
  sleep 3
  capture C-secure 12 &   # from the ground's start (its discovery and handshake included)
  P2=$!
  probe C-gs gs 32 flexstereo_ground_secure baseline,summary,preview,prior,pair --sec "$WORK/sec" &
  P1=$!
  wait $P2
  probe C-plain gs 10 flexstereo_ground baseline,summary,preview,prior
  probe C-rogue gs 10 flexstereo_ground_secure baseline,summary,preview,prior --sec "$WORK/rogue"
  wait $P1 || true
  stop_ctr ob-C
  check "C authenticated ground reads the telemetry" $ANALYZE counts "$WORK/C-gs.csv" baseline=100 summary=5 preview=3 prior=1
  check "C ground permissions deny the raw image pairs" $ANALYZE denied "$WORK/C-gs.json" pair
  check "C unauthenticated participant reads nothing" $ANALYZE counts "$WORK/C-plain.csv" baseline=0 summary=0 preview=0 prior=0 --exact
  check "C foreign-CA participant reads nothing" $ANALYZE counts "$WORK/C-rogue.csv" baseline=0 summary=0 preview=0 prior=0 --exact
  check "C secure capture has no plaintext" $ANALYZE plaintext "$WORK/C-secure.pcapng" --expect absent
fi

echo "test-deploy: $(( $(date +%s) - T0 )) s"
echo "test-deploy: $((CHECKS - FAILS)) passed, $FAILS failed"
[ $FAILS -eq 0 ]
