#!/usr/bin/env bash
# Layers point one way: host_tools, sim -> firmware -> hal. This test fails when a file includes
# a layer above its own (hal including firmware, firmware including sim or host_tools, ...).
set -u
root="$1"
status=0
check() {  # check DIR FORBIDDEN_PREFIX...
  local dir="$1"; shift
  for bad in "$@"; do
    if hits=$(grep -rnE "#include [\"<]${bad}/" "$root/$dir" --include='*.hpp' --include='*.cpp' --include='*.h' 2>/dev/null); then
      [ -n "$hits" ] && { echo "layering violation: $dir must not include $bad/:"; echo "$hits"; status=1; }
    fi
  done
}
check hal firmware sim host_tools
check firmware sim host_tools
check sim host_tools
exit $status
