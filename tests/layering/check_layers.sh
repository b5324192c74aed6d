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

# Inside sim: the plant is the world the firmware's model is checked against, so sim/plant may use
# firmware/model's kinematics and parameters (geometry, initial conditions) but never its
# dynamics: not the dynamics headers, nor a firmware/model header that includes one.
dynamics=(dynamics.hpp dynamics_model.hpp inverse_dynamics.hpp)
grown=1
while [ "$grown" = 1 ]; do
  grown=0
  for h in "$root"/firmware/model/*.hpp; do
    name="$(basename "$h")"
    case " ${dynamics[*]} " in *" $name "*) continue ;; esac
    for d in "${dynamics[@]}"; do
      if grep -qE "#include [\"<]firmware/model/${d}[\">]" "$h"; then
        dynamics+=("$name"); grown=1; break
      fi
    done
  done
done
for d in "${dynamics[@]}"; do
  if hits=$(grep -rnE "#include [\"<]firmware/model/${d}[\">]" "$root/sim/plant" --include='*.hpp' --include='*.cpp' 2>/dev/null); then
    [ -n "$hits" ] && { echo "layering violation: sim/plant must not use the model's dynamics (firmware/model/$d):"; echo "$hits"; status=1; }
  fi
done
exit $status
