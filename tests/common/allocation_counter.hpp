// tests/common/allocation_counter.hpp: counts heap allocations in a test binary. Linking the
// object library hip_test_allocation_counter replaces the global operator new/delete with
// versions that count while `allocation_counting` is true, so a test can assert that a code path
// (a control step, a node cycle, a bus frame) allocates nothing. One definition for every
// zero-allocation test.
#pragma once

#include <atomic>

namespace hip::test {

extern std::atomic<bool> allocation_counting;
extern std::atomic<long> allocation_count;

}  // namespace hip::test
