#!/usr/bin/env bash
# tests/app/run_vcan_two_process.sh RUN_VM CACHE HIP_FIRMWARE_STATIC HIP_SIM GUEST_SCRIPT: the host
# side of app.two_process_vcan. Boots the vcan VM (scripts/vcan-vm/run-vm.sh: Debian's kernel,
# busybox, vcan0, guest time from the instruction count) with the static hip-firmware and the
# dynamic hip-sim, and runs GUEST_SCRIPT (tests/app/vcan_two_process.sh) there.
# hip-sim cannot be static (Debian ships Simbody as shared libraries only), so it goes in with
# every library ldd resolves for it, and the loader, at the same paths as here: the guest's ld.so
# then finds them where this machine's does. util-linux chrt and taskset come along (they need
# only libc, which is among those), for the real-time priorities inside the guest.
set -euo pipefail
[ $# -eq 5 ] || { echo "usage: $0 RUN_VM CACHE HIP_FIRMWARE_STATIC HIP_SIM GUEST_SCRIPT" >&2; exit 2; }
run_vm=$1 cache=$2 fw=$3 sim=$4 guest=$5
files=(--file "$sim:/usr/bin/hip-sim" --file "$guest:/vcan_two_process.sh")
libs="$(LC_ALL=C ldd "$sim" | awk '$2 == "=>" && $3 ~ /^\// { print $3 } $1 ~ /^\// { print $1 }')"
[ -n "$libs" ] || { echo "run_vcan_two_process: ldd found no libraries for $sim" >&2; exit 1; }
while read -r lib; do
  [ -n "$lib" ] && files+=(--file "$lib:$lib")
done <<< "$libs"
for t in /usr/bin/chrt /usr/bin/taskset; do
  [ -x "$t" ] && files+=(--file "$t:$t")
done
exec "$run_vm" --cache "$cache" --icount 0 --memory 768 --timeout 540 --binary "$fw" "${files[@]}" \
  -- sh /vcan_two_process.sh
