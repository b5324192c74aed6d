// firmware/control/telemetry_ring.hpp: a fixed-size single-producer / single-consumer ring of
// telemetry records. The control cycle pushes (never blocks: a full ring drops the new record and
// counts it); the host-side task drains outside the cycle. Lock-free with acquire/release atomics
// on the two indices (the classic Lamport queue); capacity is a power of two so the indices can
// run freely and wrap by masking. No heap: the storage is a member array.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace hip::control {

template <typename T, std::size_t N>
class TelemetryRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "capacity must be a power of two");

 public:
  static constexpr std::size_t capacity() noexcept { return N; }

  // Producer side (the control cycle).
  bool push(const T& v) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    if (head - tail == N) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    buf_[head & (N - 1)] = v;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Consumer side (outside the cycle).
  bool pop(T& out) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    if (head == tail) return false;
    out = buf_[tail & (N - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  std::size_t size() const noexcept {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }
  bool empty() const noexcept { return size() == 0; }
  std::uint32_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  std::array<T, N> buf_{};
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
  std::atomic<std::uint32_t> dropped_{0};  // 32-bit: lock-free on the Cortex-M4 too
};

}  // namespace hip::control
