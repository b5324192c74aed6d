#!/usr/bin/env bash
# tests/hal/run_in_netns.sh CMD...: runs a multicast test in a network namespace of its own, with
# only loopback up and the multicast range routed to lo, so nothing can leave the machine and
# python-can peers (which join on the route's interface) meet us on lo. As root: unshare -n;
# otherwise an unprivileged user namespace (unshare -rn) where the kernel allows it. Without a
# namespace, or without the tools to set it up (ip from iproute2, unshare from util-linux), the
# test fails naming what is missing: in the host's namespace the python-can peers may not join
# and the test would measure something else.
set -u
fail() { echo "run_in_netns: FAIL: $*" >&2; exit 1; }
command -v ip > /dev/null || fail "'ip' not found (Debian package iproute2: run scripts/setup)"
command -v unshare > /dev/null || fail "'unshare' not found (Debian package util-linux)"
inner='ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec "$@"'
if [ "$(id -u)" -eq 0 ] && unshare -n true 2>/dev/null; then
  exec unshare -n bash -c "$inner" bash "$@"
elif unshare -rn true 2>/dev/null; then
  exec unshare -rn bash -c "$inner" bash "$@"
fi
fail "no network namespace: neither 'unshare -n' (as root) nor 'unshare -rn' (user namespace) works here"
