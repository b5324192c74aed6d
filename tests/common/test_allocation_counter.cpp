// tests/common/test_allocation_counter.cpp: the allocation counter sees every way a code path can
// take heap memory, so a zero count in the zero-allocation tests means no allocation, not an
// allocation the counter could not see.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "tests/common/allocation_counter.hpp"

namespace {

// The pointer escapes, so the compiler cannot drop an allocation and its release as a pair.
template <typename T>
void escape(T* p) {
  asm volatile("" : : "r"(p) : "memory");
}

struct alignas(64) Wide {
  char bytes[64];
};

template <typename F>
long allocations_of(F&& f) {
  hip::test::allocation_count = 0;
  hip::test::allocation_counting = true;
  f();
  hip::test::allocation_counting = false;
  return hip::test::allocation_count.load();
}

TEST(AllocationCounter, SeesEveryForm) {
  // Each form allocates once and releases what it took (releases are not counted), so the
  // sanitizer run's leak check stays quiet.
  EXPECT_EQ(allocations_of([] {
              int* p = new int(3);
              escape(p);
              delete p;
            }),
            1)
      << "operator new";
  EXPECT_EQ(allocations_of([] {
              int* p = new int[8];
              escape(p);
              delete[] p;
            }),
            1)
      << "operator new[]";
  EXPECT_EQ(allocations_of([] {
              int* p = new (std::nothrow) int(1);
              escape(p);
              delete p;
            }),
            1)
      << "nothrow new";
  EXPECT_EQ(allocations_of([] {
              Wide* p = new Wide;
              escape(p);
              delete p;
            }),
            1)
      << "aligned new";
  EXPECT_EQ(allocations_of([] {
              void* p = std::malloc(24);
              escape(p);
              std::free(p);
            }),
            1)
      << "malloc";
  EXPECT_EQ(allocations_of([] {
              void* p = std::calloc(3, 8);
              escape(p);
              std::free(p);
            }),
            1)
      << "calloc";
  EXPECT_EQ(allocations_of([] {
              void* p = std::aligned_alloc(64, 128);
              escape(p);
              std::free(p);
            }),
            1)
      << "aligned_alloc";
  EXPECT_EQ(allocations_of([] {
              void* p = nullptr;
              EXPECT_EQ(posix_memalign(&p, 64, 100), 0);
              escape(p);
              std::free(p);
            }),
            1)
      << "posix_memalign";
  void* grown = std::malloc(8);
  EXPECT_EQ(allocations_of([&] {
              grown = std::realloc(grown, 4096);
              escape(grown);
            }),
            1)
      << "realloc";
  std::free(grown);
  EXPECT_EQ(allocations_of([] {
              char* p = strdup("a string the C library copies");
              escape(p);
              std::free(p);
            }),
            1)
      << "strdup";
  EXPECT_GE(allocations_of([] {
              std::vector<double> v(100);
              escape(v.data());
            }),
            1)
      << "std::vector";
  EXPECT_EQ(allocations_of([] {
              std::string s("short");
              escape(s.data());
            }),
            0)
      << "a short string stays in place";
}

TEST(AllocationCounter, CountsOnlyWhileCounting) {
  hip::test::allocation_count = 0;
  hip::test::allocation_counting = false;
  auto p = std::make_unique<int[]>(16);
  escape(p.get());
  EXPECT_EQ(hip::test::allocation_count.load(), 0);
}

}  // namespace
