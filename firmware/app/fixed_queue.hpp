// firmware/app/fixed_queue.hpp: a bounded FIFO over a member array for the application's
// single-threaded queues (host frames waiting for the host stage, decoded commands, replies).
// No heap, no atomics (one thread uses it: the control cycle); a full queue refuses the new
// element and counts it, so the caller decides what a drop means.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace hip::app {

template <typename T, std::size_t N>
class FixedQueue {
  static_assert(N >= 1);

 public:
  bool push(const T& v) noexcept {
    if (size_ == N) {
      ++dropped_;
      return false;
    }
    buf_[(head_ + size_) % N] = v;
    ++size_;
    return true;
  }
  bool pop(T& out) noexcept {
    if (size_ == 0) return false;
    out = buf_[head_];
    head_ = (head_ + 1) % N;
    --size_;
    return true;
  }
  const T* front() const noexcept { return size_ ? &buf_[head_] : nullptr; }
  void clear() noexcept { head_ = size_ = 0; }
  std::size_t size() const noexcept { return size_; }
  bool empty() const noexcept { return size_ == 0; }
  static constexpr std::size_t capacity() noexcept { return N; }
  std::uint64_t dropped() const noexcept { return dropped_; }

 private:
  std::array<T, N> buf_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace hip::app
