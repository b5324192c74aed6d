// firmware/port/stm32f405/spsc_ring.hpp: a fixed-capacity single-producer single-consumer ring
// for passing CAN frames between an interrupt and the cycle without locks or masking. The
// producer owns head_, the consumer owns tail_; each publishes its index with a release store
// after touching the slot and reads the other's with an acquire load (on the Cortex-M4 these are
// plain word accesses plus DMB, always lock-free). One slot is never left empty: indices run
// freely and wrap modulo 2^32, so all N slots are usable.
// Written by hand: a lock-free ring that needs no heap and fits an ISR is ten lines; boost's
// spsc_queue would drag Boost into the firmware build.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace hip::port {

template <typename T, std::size_t N>
class SpscRing {
  static_assert(N > 0 && (N & (N - 1)) == 0, "capacity must be a power of two");
  static_assert(std::atomic<std::uint32_t>::is_always_lock_free);

 public:
  static constexpr std::size_t kCapacity = N;

  // Producer side. Returns false (and drops nothing already queued) when full.
  bool push(const T& value) noexcept {
    const std::uint32_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= N) return false;
    slots_[head & (N - 1)] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Consumer side. Returns false when empty.
  bool pop(T& out) noexcept {
    const std::uint32_t tail = tail_.load(std::memory_order_relaxed);
    if (head_.load(std::memory_order_acquire) == tail) return false;
    out = slots_[tail & (N - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Either side; exact for the caller's own side, a snapshot of the other.
  std::size_t size() const noexcept {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }
  bool empty() const noexcept { return size() == 0; }

 private:
  std::array<T, N> slots_{};
  std::atomic<std::uint32_t> head_{0};
  std::atomic<std::uint32_t> tail_{0};
};

}  // namespace hip::port
