// firmware/port/stm32f405/runtime.cpp: the few C/C++ runtime hooks a freestanding image needs
// once exceptions, RTTI and the heap are gone.
// - operator delete: a class with a virtual destructor (hal::CanBus) gets a deleting destructor
//   that names operator delete, even though nothing here is ever allocated. Defining delete (and
//   not new) keeps that reference out of libstdc++ and its malloc; the link still fails if any code
//   calls new or malloc (see CMakeLists.txt). Reaching it is a bug, so it halts.
// - __cxa_pure_virtual: called only through a half-built object; halts.
// - abort: newlib's assert/abort path; halts with the fault log.
// - atexit: the image never exits, so destructors of statics never need to run; registering
//   them is a no-op (newlib's atexit list would only be dead weight).
#include <cstddef>

#include "firmware/port/stm32f405/startup.hpp"
#include "firmware/port/stm32f405/uart_log.hpp"

namespace {
[[noreturn]] void runtime_fault(const char* what) {
  hip::port::log::put("fault: ");
  hip::port::log::line(what);
  hip::port::log::flush_polled();
  hip_port_halt(4);
}
}  // namespace

void operator delete(void*) noexcept { runtime_fault("operator delete called (no heap)"); }
void operator delete(void*, std::size_t) noexcept {
  runtime_fault("operator delete called (no heap)");
}

extern "C" void __cxa_pure_virtual() { runtime_fault("pure virtual call"); }
extern "C" void abort() { runtime_fault("abort"); }
extern "C" int atexit(void (*)()) { return 0; }
