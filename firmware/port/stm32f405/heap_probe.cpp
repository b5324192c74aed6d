// firmware/port/stm32f405/heap_probe.cpp: an image that allocates, built only by the test
// mcu.no_heap_link_fails: its link must fail, which proves the port's no-heap rule is enforced by
// the linker and not by convention. The sizes come from a volatile and the pointers escape into
// one, so the compiler cannot elide either allocation.
#include <cstddef>
#include <cstdlib>
#include <new>

#include "firmware/port/stm32f405/startup.hpp"

namespace {
volatile std::size_t g_size = 16;
void* volatile g_sink = nullptr;
}  // namespace

extern "C" int hip_image_main() {
  g_sink = std::malloc(g_size);
  g_sink = new int[g_size];
  return 0;
}
