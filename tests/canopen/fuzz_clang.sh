#!/usr/bin/env bash
# tests/canopen/fuzz_clang.sh CLANGXX SOURCE_DIR WORK_DIR RUNS: builds the PDO decoder fuzz target
# with clang++ -fsanitize=fuzzer,address,undefined and runs libFuzzer for RUNS inputs, seeded
# (-seed=1) so a run is repeatable. Fails on any crash, sanitizer report or property violation.
# tests/canopen/fuzz_corpus/ holds inputs that once failed (regressions); they run first.
set -eu
cxx="$1"; src="$2"; work="$3"; runs="$4"
mkdir -p "$work/corpus"
cp "$src"/tests/canopen/fuzz_corpus/* "$work/corpus/" 2>/dev/null || true
"$cxx" -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -I"$src" "$src/tests/canopen/fuzz_pdo_decoder.cpp" "$src/firmware/canopen/pdo_codec.cpp" \
  -o "$work/fuzz_pdo_decoder"
cd "$work"
./fuzz_pdo_decoder -seed=1 -runs="$runs" -max_len=64 corpus
