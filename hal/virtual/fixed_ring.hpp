// hal/virtual/fixed_ring.hpp: a FIFO ring whose capacity is fixed when it is constructed. The one
// allocation happens at start-up; push/pop never allocate, so the bus path stays heap-free.
// (std::deque/std::queue allocate per block; no standard container offers a runtime-sized,
// non-growing ring, hence this small one.)
#pragma once

#include <cstddef>
#include <memory>

namespace hip::hal {

template <typename T>
class FixedRing {
 public:
  FixedRing() = default;
  explicit FixedRing(std::size_t capacity)
      : slots_(capacity ? std::make_unique<T[]>(capacity) : nullptr), capacity_(capacity) {}

  std::size_t capacity() const noexcept { return capacity_; }
  std::size_t size() const noexcept { return size_; }
  bool empty() const noexcept { return size_ == 0; }
  bool full() const noexcept { return size_ == capacity_; }

  // Returns false (and stores nothing) when the ring is full.
  bool push(const T& value) noexcept {
    if (full()) return false;
    std::size_t tail = head_ + size_;
    if (tail >= capacity_) tail -= capacity_;
    slots_[tail] = value;
    ++size_;
    return true;
  }

  T& front() noexcept { return slots_[head_]; }
  const T& front() const noexcept { return slots_[head_]; }

  void pop() noexcept {
    if (empty()) return;
    if (++head_ == capacity_) head_ = 0;
    --size_;
  }

  void clear() noexcept { head_ = size_ = 0; }

 private:
  std::unique_ptr<T[]> slots_;
  std::size_t capacity_ = 0;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

}  // namespace hip::hal
