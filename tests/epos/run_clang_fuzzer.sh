#!/usr/bin/env bash
# tests/epos/run_clang_fuzzer.sh: builds the frame fuzz target with clang++ -fsanitize=fuzzer
# (libFuzzer, plus ASan/UBSan) straight from the sources and runs it for RUNS inputs.
# Usage: run_clang_fuzzer.sh SOURCE_DIR WORK_DIR RUNS. Fails naming the package when clang++ is absent.
set -euo pipefail
src="$1"; work="$2"; runs="$3"
command -v clang++ >/dev/null || { echo "FAIL: clang++ not found (Debian packages clang, libclang-rt-14-dev: run scripts/setup)"; exit 1; }
mkdir -p "$work/corpus"
sources=(object_dictionary od_table sdo_server pdo_engine error_manager power_state_machine
         motion_cascade epos4_drive homing_mode parameter_store profile_position_setpoints
         trapezoidal_profile)
files=()
for s in "${sources[@]}"; do files+=("$src/sim/epos/$s.cpp"); done
files+=("$src/hal/linux/text_file.cpp")  # the parameter store's file (sim/epos/parameter_store.cpp)
clang++ -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -I"$src" "${files[@]}" "$src/tests/epos/fuzz_epos_frames.cpp" -lfmt -o "$work/fuzz_epos_frames"
"$work/fuzz_epos_frames" -runs="$runs" -seed=1 -max_len=512 "$work/corpus"
