#!/usr/bin/env bash
# tests/hal/run_in_netns.sh CMD...: runs a multicast test in a network namespace of its own, with
# only loopback up and the multicast range routed to lo, so nothing can leave the machine and
# python-can peers (which join on the route's interface) meet us on lo. As root: unshare -n;
# otherwise an unprivileged user namespace (unshare -rn) where the kernel allows it; else the
# command runs as is (our sockets are loopback-only anyway; python-can peers may then not join).
set -u
inner='ip link set lo up && ip route add 224.0.0.0/4 dev lo 2>/dev/null; exec "$@"'
if [ "$(id -u)" -eq 0 ] && unshare -n true 2>/dev/null; then
  exec unshare -n bash -c "$inner" bash "$@"
elif unshare -rn true 2>/dev/null; then
  exec unshare -rn bash -c "$inner" bash "$@"
fi
echo "run_in_netns: no network namespace available; running in the host's namespace" >&2
exec "$@"
