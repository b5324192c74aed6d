#!/usr/bin/env bash
# tests/host_tools/test_hipctl_commission.sh HIPCTL EPOS_SIM: `hipctl commission` against emulated
# EPOS4 drives (epos-sim, brushed DC motors fitted) over the software bus, run inside
# tests/hal/run_in_netns.sh. One drive per wiring mistake beside a correct one: the correct axis
# passes, each wrong one is refused naming its axis and what to change (reversed motor, reversed
# encoder: polarity; 500-line encoder: resolution; a drive delivering twice the current: torque
# scaling), exit 1, one line. A correct rig passes and --store saves it through 1010 into
# epos-sim's --store file: a restarted epos-sim comes up with the commissioned configuration;
# "load" (1011) brings the factory values back; a corrupt store file is refused at start (exit 2,
# one line). A running controller (its heartbeat on the bus) makes commission refuse.
set -u
# SDO answers get 2 s: on a loaded machine epos-sim can stall past the 0.5 s default.
hipctl="$1"; sim="$2"
bus="udp:239.74.163.2:43173"
tmp="$(mktemp -d)"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; wait "$p" 2>/dev/null; done; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
start_sim() {  # start_sim NODES ARGS...
  local nodes="$1"; shift
  "$sim" --bus "$bus" --nodes "$nodes" --fitted-motor dc "$@" > "$tmp/sim.out" 2>&1 &
  sim_pid=$!; pids+=("$sim_pid")
  for _ in $(seq 50); do
    "$hipctl" sdo read --bus "$bus" "${nodes%%,*}" 1000 --timeout 0.1 > /dev/null 2>&1 && return 0
    sleep 0.1
  done
  fail "epos-sim did not answer: $(cat "$tmp/sim.out")"
}
stop_sim() { kill "$sim_pid"; wait "$sim_pid" 2>/dev/null; }
expect() {  # expect RC PATTERN CMD...: exit code and a pattern in stdout+stderr
  local want_rc="$1" pat="$2"; shift 2
  local rc
  "$@" > "$tmp/out" 2> "$tmp/err"; rc=$?
  [ "$rc" -eq "$want_rc" ] || fail "$*: exit $rc, wanted $want_rc: $(cat "$tmp/out" "$tmp/err")"
  cat "$tmp/out" "$tmp/err" | grep -Eq -- "$pat" || fail "$*: output lacks /$pat/: $(cat "$tmp/out" "$tmp/err")"
  if [ "$want_rc" -ne 0 ]; then
    [ "$(wc -l < "$tmp/err")" -eq 1 ] || fail "$*: stderr is not one line: $(cat "$tmp/err")"
  fi
}

# A correct drive and one per wiring mistake.
start_sim 1,2,3,4,5 --miswire 2:reversed-motor --miswire 3:reversed-encoder \
  --miswire 4:encoder-counts=2000 --miswire 5:rated-torque=2
expect 1 'commissioning refused, do not enable' "$hipctl" commission --timeout 2 --bus "$bus" --nodes 1,2,3,4,5
err="$(cat "$tmp/err")"; out="$(cat "$tmp/out")"
printf '%s\n' "$out" | grep -q '^axis 1 (node 1): ok: polarity' || fail "the correct axis did not pass: $out"
for n in 2 3 4 5; do
  printf '%s\n' "$out" | grep -q "^axis $n (node $n): REFUSED" || fail "axis $n not refused: $out"
done
printf '%s\n' "$err" | grep -q 'axis 2 (node 2): motor and encoder polarity disagree.*swap the motor leads or the encoder channels A and B' || fail "axis 2: $err"
printf '%s\n' "$err" | grep -q 'axis 3 (node 3): motor and encoder polarity disagree' || fail "axis 3: $err"
# (the fitted 2000 counts/turn against 4096 configured: 0.49x; the host's timing spreads it a little)
printf '%s\n' "$err" | grep -Eq 'axis 4 \(node 4\): encoder resolution mismatch: .* \(0\.[45][0-9]x\): the encoder has about (1[6-9]|2[0-4])[0-9]{2} counts/turn; set 3010:01' || fail "axis 4: $err"
printf '%s\n' "$err" | grep -Eq 'axis 5 \(node 5\): torque scaling wrong: .* \((1\.9[0-9]|2\.0[0-9])x\).*check 6076' || fail "axis 5: $err"
printf '%s\n' "$err" | grep -q 'axis 1 (node 1)' && fail "the correct axis is named among the refusals: $err"
# Nothing stays enabled after a refusal: every drive is back in "ready to switch on" or below.
for n in 1 2 3 4 5; do
  sw="$("$hipctl" sdo read --timeout 2 --bus "$bus" "$n" 6041 | awk '{print $3}')"
  [ $(( sw & 0x6F )) -ne $(( 0x27 )) ] || fail "node $n left enabled (6041 = $sw)"
done
stop_sim

# A correct rig, stored; the store survives a restart of the drives.
store="$tmp/drives.store"
start_sim 1,2 --store "$store"
expect 0 '^commissioned: 2 axis\(es\) passed' "$hipctl" commission --timeout 2 --bus "$bus" --nodes 1,2 --store
grep -q '^stored on the drives (1010:01 "save")' "$tmp/out" || fail "no store line: $(cat "$tmp/out")"
grep -q '^node 2 0x6402:00 1$' "$store" || fail "store file lacks node 2's motor type: $(head "$store")"
stop_sim
start_sim 1,2 --store "$store"
expect 0 '^0x6402:00 u16 1$' "$hipctl" sdo read --timeout 2 --bus "$bus" 2 6402 --type u16
expect 0 '^0x30A0:01 u32 1005310$' "$hipctl" sdo read --timeout 2 --bus "$bus" 1 30A0:01
expect 0 '^0x3000:01 u32 1$' "$hipctl" sdo read --timeout 2 --bus "$bus" 1 3000:01
# 1011 "load" (0x64616F6C): the factory values after the next reset.
expect 0 'written' "$hipctl" sdo write --timeout 2 --bus "$bus" 2 1011:01 0x64616F6C --type u32
"$hipctl" can send "$bus" '000#8102' > /dev/null || fail "NMT reset node"
sleep 0.3
expect 0 '^0x6402:00 u16 10$' "$hipctl" sdo read --timeout 2 --bus "$bus" 2 6402 --type u16
expect 0 '^0x6402:00 u16 1$' "$hipctl" sdo read --timeout 2 --bus "$bus" 1 6402 --type u16
expect 1 'cannot be stored|data cannot be transferred' "$hipctl" sdo write --timeout 2 --bus "$bus" 1 1010:01 5 --type u32

# The controller's heartbeat on the bus: commission refuses and touches nothing.
( for _ in $(seq 40); do "$hipctl" can send "$bus" '77F#05' > /dev/null 2>&1; sleep 0.05; done ) &
pids+=("$!")
expect 1 'the controller \(node 127\) is running and owns the drives' "$hipctl" commission --timeout 2 --bus "$bus" --nodes 1
stop_sim

# A corrupt store file is refused at start.
sed -i 's/^node 1 0x6402:00 1$/node 1 0x6402:00 11/' "$store"
out="$("$sim" --bus "$bus" --nodes 1 --store "$store" 2>&1)"; rc=$?
[ "$rc" -eq 2 ] || fail "corrupt store: exit $rc, wanted 2: $out"
[ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] || fail "corrupt store: not one line: $out"
printf '%s\n' "$out" | grep -q "parameter store '.*drives.store': CRC mismatch" || fail "corrupt store: $out"
echo "hipctl commission against epos-sim: ok"
