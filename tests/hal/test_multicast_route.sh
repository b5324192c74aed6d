#!/usr/bin/env bash
# tests/hal/test_multicast_route.sh HIPCTL PYTHON: python-can's udp_multicast peers and the
# software bus on an ordinary host, where the multicast group follows the default route to a
# network interface rather than lo (python-can sends and joins there; the bus stays on lo:
# hal/linux/udp_bus.hpp). The script builds a network namespace of its own shaped like such a
# host (loopback plus a veth pair, leading nowhere, that carries the default route) and checks
# both directions with no route for the group: the README's logger command hears `hipctl can
# send`, and `hipctl can dump` hears a python-can sender. Nothing leaves the namespace: both sides
# send with TTL 0, and the veth's peer is in the same namespace.
set -u
hipctl="$1"; py="$2"
if [ "${HIP_IN_ORDINARY_NETNS:-}" != 1 ]; then
  command -v unshare > /dev/null || { echo "FAIL: unshare (util-linux) not found"; exit 1; }
  command -v ip > /dev/null || { echo "FAIL: ip (iproute2) not found: run scripts/setup"; exit 1; }
  if [ "$(id -u)" -eq 0 ]; then ns=(unshare -n); else ns=(unshare -rn); fi
  exec env HIP_IN_ORDINARY_NETNS=1 "${ns[@]}" bash "$0" "$@"
fi
fail() { echo "FAIL: $*"; exit 1; }
ip link set lo up &&
  ip link add hipv0 type veth peer name hipv1 &&
  ip addr add 10.254.0.1/24 dev hipv0 &&
  ip link set hipv0 up && ip link set hipv1 up &&
  ip route add default via 10.254.0.2 dev hipv0 || fail "cannot build the namespace"

group=239.74.163.2; port=43131; bus="udp:$group:$port"
ip route get "$group" | grep -q "dev hipv0" || fail "the group is not routed like an ordinary host's: $(ip route get "$group")"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT

# python-can hears the bus: the README's logger command while hipctl sends one frame.
timeout 3 "$py" -m can.logger -i udp_multicast -c "$group" --port="$port" --hop-limit=0 > "$tmp/logger.out" 2>&1 &
logger=$!
sleep 1.5  # python-can has joined
"$hipctl" can send "$bus" 123#CAFE || fail "hipctl can send"
wait $logger
grep -Eiq "ID: 0*123 .* ca fe" "$tmp/logger.out" || fail "python-can's logger did not hear the bus: $(cat "$tmp/logger.out")"

# The bus hears python-can.
"$hipctl" can dump "$bus" --count 1 --timeout 5 > "$tmp/dump.log" 2> "$tmp/dump.err" &
dump=$!
sleep 0.5
"$py" - "$group" "$port" <<'PY' || fail "python-can could not send"
import sys, time, can
bus = can.Bus(interface="udp_multicast", channel=sys.argv[1], port=int(sys.argv[2]), hop_limit=0)
time.sleep(0.3)
bus.send(can.Message(arbitration_id=0x321, data=bytes([1, 2, 3]), is_extended_id=False))
time.sleep(0.3)
bus.shutdown()
PY
wait $dump || fail "hipctl can dump heard nothing from python-can ($(cat "$tmp/dump.err"))"
grep -q "udp 321#010203" "$tmp/dump.log" || fail "dump: $(cat "$tmp/dump.log")"
echo "python-can on an ordinary host, both directions, no route for the group: ok"
