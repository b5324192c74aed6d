// tests/common/allocation_counter.cpp: the counting global operator new/delete (see the header).
#include "tests/common/allocation_counter.hpp"

#include <cstdlib>
#include <new>

namespace hip::test {
std::atomic<bool> allocation_counting{false};
std::atomic<long> allocation_count{0};
}  // namespace hip::test

void* operator new(std::size_t n) {
  if (hip::test::allocation_counting.load(std::memory_order_relaxed)) {
    hip::test::allocation_count.fetch_add(1, std::memory_order_relaxed);
  }
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
