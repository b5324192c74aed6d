# tests/host_tools/firmware_alone.sh: sourced by the hipctl tests against hip-firmware without
# drives (the controller stays in configuring, where gains and parameter uploads are accepted),
# with its parameter store in a file (--param-store, the Linux stand-in for the MCU's flash).
# Needs: fw bus set. Defines tmp (a fresh directory, removed at exit), fail() (with the firmware's
# log), start_fw (the firmware for up to 20 s, waiting for its boot line in a fresh log) and
# stop_fw (SIGINT: a clean shutdown); a firmware still running at exit is killed.
tmp="$(mktemp -d)"
pid=""
cleanup() { [ -n "$pid" ] && kill "$pid" 2>/dev/null && wait "$pid" 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; [ -f "$tmp/fw.log" ] && sed 's/^/  fw: /' "$tmp/fw.log" >&2; exit 1; }

start_fw() {
  rm -f "$tmp/fw.log"
  "$fw" --bus "$bus" --assume-home-pose --param-store "$tmp/store.bin" --duration 20 > "$tmp/fw.log" 2>&1 &
  pid=$!
  for _ in $(seq 100); do grep -qs 'hip-firmware: 1 kHz' "$tmp/fw.log" && return; sleep 0.1; done
  fail "hip-firmware did not start"
}
stop_fw() { kill -INT "$pid" 2>/dev/null; wait "$pid" 2>/dev/null; pid=""; }
