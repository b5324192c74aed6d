// tests/sanitize/ubsan_probe.cpp: a deliberate signed integer overflow, for
// sanitize.ubsan_finding_fails (UBSan, built with -fno-sanitize-recover, must stop the program).
// The operand comes from argc so that the compiler cannot fold it away.
#include <climits>
#include <cstdio>

int main(int argc, char**) {
  volatile int big = INT_MAX - 1 + argc;  // INT_MAX with no arguments
  const int sum = big + 1;
  std::printf("probe: survived (%d)\n", sum);
  return 0;
}
