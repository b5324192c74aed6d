// tests/sanitize/asan_probe.cpp: a deliberate heap-buffer overflow, for sanitize.asan_finding_fails
// (AddressSanitizer must stop the program at the write). The index comes from argc so that the
// compiler cannot see the overflow and reject or remove it.
#include <cstdio>
#include <memory>

int main(int argc, char**) {
  auto buffer = std::make_unique<int[]>(4);
  const int index = 3 + argc;  // 4 with no arguments: one past the end
  buffer[index] = 1;
  std::printf("probe: survived (%d)\n", buffer[0]);
  return 0;
}
