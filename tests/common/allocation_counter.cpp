// tests/common/allocation_counter.cpp: counts every heap allocation of a test binary (see the
// header). Counting at operator new alone would miss malloc, calloc, realloc, strdup and the C
// library's own buffers, so the count sits at the C allocator, which every C++ allocation form
// (plain, array, nothrow and aligned new) reaches:
// - in an ordinary build, this executable defines the malloc family and forwards to glibc's
//   __libc_* entry points (the executable's definitions win over libc's for every library too);
// - under AddressSanitizer, which owns malloc, the sanitizer's own allocation hook counts instead
//   (replacing malloc there would hand ASan's allocator pointers it did not make).
#include "tests/common/allocation_counter.hpp"

#include <cerrno>
#include <cstddef>

namespace hip::test {
std::atomic<bool> allocation_counting{false};
std::atomic<long> allocation_count{0};
}  // namespace hip::test

namespace {
inline void count_one() {
  if (hip::test::allocation_counting.load(std::memory_order_relaxed)) {
    hip::test::allocation_count.fetch_add(1, std::memory_order_relaxed);
  }
}
}  // namespace

#if defined(__SANITIZE_ADDRESS__)
// The sanitizer runtime's hook (compiler-rt's sanitizer/allocator_interface.h, which GCC does not
// install; libasan exports the function).
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*,
                                                                             std::size_t),
                                                         void (*free_hook)(const volatile void*));

namespace {
void on_malloc(const volatile void*, std::size_t) { count_one(); }
void on_free(const volatile void*) {}
[[maybe_unused]] const int hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace

#else

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  count_one();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  count_one();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  count_one();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t align, std::size_t n) {
  count_one();
  return __libc_memalign(align, n);
}
void* aligned_alloc(std::size_t align, std::size_t n) { return memalign(align, n); }
int posix_memalign(void** out, std::size_t align, std::size_t n) {
  if (align < sizeof(void*) || (align & (align - 1)) != 0) return EINVAL;
  void* p = memalign(align, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void free(void* p) { __libc_free(p); }
}

#endif
