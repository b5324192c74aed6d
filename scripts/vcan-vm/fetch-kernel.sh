#!/usr/bin/env bash
# scripts/vcan-vm/fetch-kernel.sh CACHE_DIR: makes Debian's stock kernel available for the
# SocketCAN VM. Resolves the metapackage linux-image-amd64 to the real linux-image-<abi>-amd64
# every time (the ABI moves with point releases), downloads that .deb with `apt-get download`
# into CACHE_DIR unless it is already there, and extracts it with dpkg-deb -x.
# Prints the extracted tree's path on stdout. Exit 77 (skip) when the package cannot be had from
# the archive (no network, no mirror); exit 1 when a tool it needs is missing.
set -euo pipefail
cache="${1:?usage: fetch-kernel.sh CACHE_DIR}"
mkdir -p "$cache"
cache="$(cd "$cache" && pwd)"

skip() { echo "fetch-kernel: SKIP: $*" >&2; exit 77; }

for tool in apt-cache:apt apt-get:apt dpkg-deb:dpkg; do
  command -v "${tool%%:*}" >/dev/null ||
    { echo "fetch-kernel: FAIL: '${tool%%:*}' not found (Debian package ${tool#*:}; not a Debian system?)" >&2; exit 1; }
done
resolve() {
  apt-cache show --no-all-versions linux-image-amd64 2>/dev/null |
    sed -n 's/^Depends: *\(linux-image-[0-9][^ ,]*-amd64\).*/\1/p' | head -n1
}
pkg="$(resolve)"
if [ -z "$pkg" ] && [ "$(id -u)" -eq 0 ]; then
  # No package lists yet (scripts/setup updates them only when it installs something).
  apt-get update -qq >&2 || true
  pkg="$(resolve)"
fi
if [ -z "$pkg" ]; then
  # No package lists: fall back to the newest kernel .deb already in the cache.
  deb="$(ls -1t "$cache"/linux-image-*-amd64_*.deb 2>/dev/null | head -n1 || true)"
  [ -n "$deb" ] || skip "cannot resolve linux-image-amd64 (run apt-get update) and no cached kernel .deb"
else
  deb="$(ls -1 "$cache/${pkg}_"*.deb 2>/dev/null | head -n1 || true)"
  if [ -z "$deb" ]; then
    echo "fetch-kernel: downloading $pkg (linux-image-amd64) into $cache" >&2
    # _apt cannot write into a root-owned build tree: download as the caller.
    if ! (cd "$cache" && apt-get download -q -o APT::Sandbox::User="$(id -un)" "$pkg" >&2); then
      skip "apt-get download $pkg failed (no network or mirror?)"
    fi
    deb="$(ls -1 "$cache/${pkg}_"*.deb | head -n1)"
  fi
fi

name="$(basename "$deb" .deb)"
tree="$cache/$name"
if [ ! -f "$tree/.extracted" ]; then
  rm -rf "$tree.tmp"
  dpkg-deb -x "$deb" "$tree.tmp"
  touch "$tree.tmp/.extracted"
  rm -rf "$tree"
  mv "$tree.tmp" "$tree"
fi
echo "$tree"
