// tests/common/allocation_counter.hpp: counts heap allocations in a test binary. Linking the
// object library hip_test_allocation_counter counts every allocation (malloc, calloc, realloc,
// aligned allocation and every form of operator new, which reach them) while
// `allocation_counting` is true, so a test can assert that a code path (a control step, a node
// cycle, a bus frame) allocates nothing. One definition for every zero-allocation test; the
// tests `common.AllocationCounter.*` show it sees each form.
#pragma once

#include <atomic>

namespace hip::test {

extern std::atomic<bool> allocation_counting;
extern std::atomic<long> allocation_count;

}  // namespace hip::test
