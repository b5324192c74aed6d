#!/usr/bin/env bash
# tests/sanitize/expect_finding.sh PROGRAM PATTERN: PROGRAM has a deliberate bug; it must exit
# non-zero and print PATTERN (the sanitizer's report), and must not reach its last line.
set -u
out="$("$1" 2>&1)"; rc=$?
printf '%s\n' "$out"
[ $rc -ne 0 ] || { echo "FAIL: $1 exited 0: the sanitizer did not stop it"; exit 1; }
printf '%s\n' "$out" | grep -qF -- "$2" || { echo "FAIL: $1 exited $rc without '$2'"; exit 1; }
printf '%s\n' "$out" | grep -q 'probe: survived' && { echo "FAIL: $1 went on after the finding"; exit 1; }
echo "expect_finding: $1 stopped with exit $rc and the report"
