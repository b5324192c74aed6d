#!/usr/bin/env bash
# tests/format/check_format.sh ROOT: fails when a C or C++ source under ROOT is not formatted as
# ROOT/.clang-format says (100 columns, Google base). The formatter is pinned to Debian 12's
# clang-format 14 (scripts/setup): another major version formats some constructs differently, so
# the check names the version it ran. `scripts/hip format` rewrites the tree in place.
set -euo pipefail
root="${1:?usage: check_format.sh ROOT}"
cd "$root"
fmt="$(command -v clang-format-14 || command -v clang-format || true)"
[ -n "$fmt" ] || { echo "check_format: clang-format not found (scripts/setup installs it)" >&2; exit 1; }
mapfile -d '' files < <(find firmware hal sim host_tools tests -type f \
  \( -name '*.cpp' -o -name '*.hpp' -o -name '*.h' -o -name '*.c' -o -name '*.cc' \) -print0 | sort -z)
[ "${#files[@]}" -gt 0 ] || { echo "check_format: no sources under $root" >&2; exit 1; }
bad=()
for f in "${files[@]}"; do
  if ! "$fmt" --dry-run --Werror "$f" >/dev/null 2>&1; then bad+=("$f"); fi
done
if [ "${#bad[@]}" -gt 0 ]; then
  echo "check_format: ${#bad[@]} of ${#files[@]} files are not formatted ($("$fmt" --version | head -1)):" >&2
  printf '  %s\n' "${bad[@]}" >&2
  echo "run: scripts/hip format" >&2
  exit 1
fi
long="$(cat "${files[@]}" | awk 'length > 100' | wc -l)"
echo "check_format: ${#files[@]} files formatted, ${long} lines over 100 columns (clang-format leaves long string literals and comments it cannot break)"
