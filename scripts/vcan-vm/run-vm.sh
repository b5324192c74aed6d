#!/usr/bin/env bash
# scripts/vcan-vm/run-vm.sh: boots Debian's stock kernel under qemu-system-x86_64 (TCG, no
# network, no display) with a busybox-static initramfs, loads the CAN modules (can, can-raw,
# can-dev, vcan: the .deb has no modules.dep, so they are insmod-ed in the dependency order
# read from each module's .modinfo), creates vcan0 and runs a guest command as root. The guest
# prints a marker line with the command's exit code; qemu exits 0 after `poweroff -f` whatever
# happened, so this script parses the marker and exits with the guest command's code.
#
#   run-vm.sh [--cache DIR] [--binary FILE]... [--file SRC:DEST]... [--vcan N] [--timeout S] \
#             [--memory MB] [--smp N] [--icount SHIFT] -- GUEST COMMAND...
#
#   --binary FILE   copied to /bin/ in the guest (statically linked: the guest has no libc)
#   --file SRC:DEST any other file, e.g. a config
#   --vcan N        create vcan0..vcan(N-1) (default 1)
#   --smp N         guest CPUs (default 1; TCG runs each on a host thread, so two guest
#                   processes that both keep real-time loops do not share one emulated CPU)
#   --icount SHIFT  guest time from the instruction count (qemu -icount shift=SHIFT,sleep=off:
#                   2^SHIFT ns per guest instruction, idle time skipped to the next timer): the
#                   host's load and preemption no longer show up as guest time, so real-time loops
#                   in the guest keep their deadlines on a busy host (slower in wall-clock time;
#                   qemu then runs all vCPUs on one host thread)
#   GUEST COMMAND   run by busybox sh in /; e.g. `test_hal_socketcan` or
#                   `hip-sim --bus socketcan:vcan0 & hip-firmware --bus socketcan:vcan0 --for 2`
# Exit codes: the guest command's code; 77 = skip (the kernel package cannot be downloaded); 1 when
# the guest gave no marker (boot failure, timeout) or a tool is missing (qemu, busybox-static).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cache="${HIP_VM_CACHE:-$PWD/vcan-vm-cache}"
binaries=()
files=()
vcans=1
timeout_s=240
memory=256
smp=1
icount=()
while [ $# -gt 0 ]; do
  case "$1" in
    --cache) cache="$2"; shift 2 ;;
    --binary) binaries+=("$2"); shift 2 ;;
    --file) files+=("$2"); shift 2 ;;
    --vcan) vcans="$2"; shift 2 ;;
    --timeout) timeout_s="$2"; shift 2 ;;
    --memory) memory="$2"; shift 2 ;;
    --smp) smp="$2"; shift 2 ;;
    --icount) icount=(-icount "shift=$2,sleep=off"); shift 2 ;;
    --) shift; break ;;
    *) echo "run-vm: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[ $# -gt 0 ] || { echo "run-vm: missing the guest command after --" >&2; exit 2; }
guest_cmd="$*"

t_start=$(date +%s.%N)
elapsed() { awk -v a="$t_start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f s", b - a }'; }
qemu="$(command -v qemu-system-x86_64 || true)"
[ -n "$qemu" ] ||
  { echo "run-vm: FAIL: qemu-system-x86_64 not found (Debian package qemu-system-x86: run scripts/setup)" >&2; exit 1; }
# busybox-static installs a statically linked /bin/busybox (the guest has no libc).
is_static() {
  local out
  out="$(LC_ALL=C ldd "$1" 2>&1 || true)"
  [[ "$out" == *"not a dynamic executable"* || "$out" == *"statically linked"* ]]
}
busybox=/bin/busybox
is_static "$busybox" 2>/dev/null || busybox="$(command -v busybox || true)"
[ -n "$busybox" ] && is_static "$busybox" ||
  { echo "run-vm: a statically linked busybox is needed (Debian package busybox-static)" >&2; exit 1; }
for b in "${binaries[@]}"; do
  [ -x "$b" ] || { echo "run-vm: binary '$b' not found or not executable" >&2; exit 2; }
done

set +e
tree="$("$here/fetch-kernel.sh" "$cache")"
rc=$?
set -e
[ $rc -eq 0 ] || exit $rc
vmlinuz="$(ls -1 "$tree"/boot/vmlinuz-* | head -n1)"
moddir="$(ls -1d "$tree"/lib/modules/* | head -n1)"

work="$(mktemp -d "${TMPDIR:-/tmp}/hip-vm.XXXXXX")"
trap 'rm -rf "$work"' EXIT
root="$work/root"
mkdir -p "$root"/{bin,dev,proc,sys,tmp,lib/modules}
cp "$busybox" "$root/bin/busybox"

# Modules in dependency order (a module's "depends=" names come first).
declare -A seen=()
order=()
find_mod() { find "$moddir" -name "$1.ko" -o -name "$1.ko.xz" -o -name "$1.ko.zst" | head -n1; }
add_mod() {
  local name="$1" path deps d
  [ -n "${seen[$name]:-}" ] && return 0
  path="$(find_mod "$name")"
  [ -n "$path" ] || { echo "run-vm: module $name not in $(basename "$tree")" >&2; exit 1; }
  case "$path" in
    *.xz) xz -dc "$path" > "$work/$name.ko" ;;
    *.zst) zstd -dcq "$path" > "$work/$name.ko" ;;
    *) cp "$path" "$work/$name.ko" ;;
  esac
  deps="$(tr '\0' '\n' < "$work/$name.ko" | sed -n 's/^depends=//p' | head -n1)"
  for d in ${deps//,/ }; do add_mod "$d"; done
  seen[$name]=1
  order+=("$name")
  cp "$work/$name.ko" "$root/lib/modules/$name.ko"
}
for m in can can-raw can-dev vcan; do add_mod "$m"; done

for b in "${binaries[@]}"; do cp "$b" "$root/bin/"; done
for f in "${files[@]}"; do
  src="${f%%:*}"; dest="${f#*:}"
  mkdir -p "$root/$(dirname "$dest")"
  cp "$src" "$root/$dest"
done

marker="HIP-VM-RESULT"
{
  echo '#!/bin/busybox sh'
  echo '/bin/busybox --install -s /bin'
  echo 'export PATH=/bin'
  echo 'mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev 2>/dev/null'
  echo 'ip link set lo up'
  for m in "${order[@]}"; do echo "insmod /lib/modules/$m.ko || echo 'insmod $m failed'"; done
  echo "i=0; while [ \$i -lt $vcans ]; do ip link add dev vcan\$i type vcan && ip link set vcan\$i up; i=\$((i+1)); done"
  echo 'echo "hip-vm: guest ready: $(uname -r)"'
  echo 'cd /'
  printf '%s\n' "( $guest_cmd )"
  echo "echo \"$marker rc=\$?\""
  echo 'poweroff -f'
} > "$root/init"
chmod +x "$root/init"
(cd "$root" && find . | "$busybox" cpio -o -H newc 2>/dev/null | gzip -1) > "$work/initrd.gz"

echo "run-vm: kernel and initramfs ready after $(elapsed)" >&2
echo "run-vm: booting $(basename "$vmlinuz") with $(basename "$tree"), modules: ${order[*]}" >&2
log="$work/console.log"
set +e
timeout "$timeout_s" "$qemu" -accel tcg ${icount[@]+"${icount[@]}"} -smp "$smp" -m "$memory" -nic none -display none -serial stdio \
  -monitor none -no-reboot -kernel "$vmlinuz" -initrd "$work/initrd.gz" \
  -append "console=ttyS0 quiet loglevel=3 panic=-1 rdinit=/init" < /dev/null | tee "$log"
qrc=${PIPESTATUS[0]}
set -e
echo "run-vm: qemu finished after $(elapsed) (exit $qrc)" >&2
line="$(tr -d '\r' < "$log" | grep -a "^$marker rc=" | tail -n1 || true)"
if [ -z "$line" ]; then
  echo "run-vm: no '$marker' line from the guest (qemu exit $qrc; timeout ${timeout_s}s)" >&2
  exit 1
fi
exit "${line#"$marker rc="}"
