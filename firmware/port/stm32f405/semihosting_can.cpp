// firmware/port/stm32f405/semihosting_can.cpp: see semihosting_can.hpp.
#include "firmware/port/stm32f405/semihosting_can.hpp"

#include "firmware/port/stm32f405/registers.hpp"
#include "firmware/port/stm32f405/semihosting.hpp"

namespace hip::port {

bool SemihostingCan::open() noexcept {
  to_sim_ = semihosting::open("can_to_sim", 5);      // "wb"
  from_sim_ = semihosting::open("can_from_sim", 1);  // "rb"
  up_ = to_sim_ >= 0 && from_sim_ >= 0;
  return up_;
}

hal::SendStatus SemihostingCan::send(const hal::CanFrame& frame) noexcept {
  if (!frame.valid()) return hal::SendStatus::kInvalidFrame;
  if (!up_) return hal::SendStatus::kDown;
  if (tx_count_ == wire::kMaxFrames) {
    const hal::Nanos now = clock_.now();
    if (!exchange(now, now)) return hal::SendStatus::kIoError;
  }
  hal::CanFrame f = frame;
  f.timestamp = clock_.now();
  tx_[tx_count_++] = wire::to_wire(f);
  return hal::SendStatus::kOk;
}

bool SemihostingCan::exchange(hal::Nanos advance_to, hal::Nanos now) noexcept {
  wire::Header h;
  h.count = tx_count_;
  h.now_ns = now;
  h.advance_to_ns = advance_to;
  if (!semihosting::write_all(to_sim_, &h, sizeof h) ||
      !semihosting::write_all(to_sim_, tx_.data(), tx_count_ * sizeof(wire::Frame))) {
    up_ = false;
    return false;
  }
  tx_count_ = 0;
  wire::Header r;
  if (!semihosting::read_all(from_sim_, &r, sizeof r) || r.magic != wire::kMagic ||
      r.count > wire::kMaxFrames ||
      !semihosting::read_all(from_sim_, rx_.data(), r.count * sizeof(wire::Frame))) {
    up_ = false;
    return false;
  }
  rx_count_ = r.count;
  rx_next_ = 0;
  // One arrival time for the whole batch: it came in at once, while the emulated clock stood.
  rx_stamp_ = clock_.now();
  advanced_to_ = advance_to;
  ++exchanges_;
  return true;
}

hal::RecvResult SemihostingCan::receive(hal::CanFrame& out, hal::Nanos deadline) noexcept {
  if (!up_) return {hal::RecvStatus::kDown, {}};
  for (;;) {
    while (rx_next_ < rx_count_) {
      out = wire::from_wire(rx_[rx_next_++]);
      out.timestamp = rx_stamp_;  // arrival, as the bxCAN driver's receive interrupt stamps it
      if (filter_count_ == 0) return {hal::RecvStatus::kFrame, {}};
      for (std::size_t i = 0; i < filter_count_; ++i) {
        if (hal::filter_matches(filters_[i], out)) return {hal::RecvStatus::kFrame, {}};
      }
    }
    hal::Nanos now = clock_.now();
    const hal::Nanos to = deadline > now ? deadline : now;
    // Nothing new to say and the world already at `to`: nothing can have come.
    if (tx_count_ > 0 || to > advanced_to_) {
      if (!exchange(to, now)) return {hal::RecvStatus::kDown, {}};
      if (rx_count_ > 0) continue;
      now = rx_stamp_;  // the clock as the exchange ended
    }
    if (now >= deadline) return {hal::RecvStatus::kTimeout, {}};
    wait_for_interrupt();  // as on the bus: until the tick
  }
}

bool SemihostingCan::set_filters(std::span<const hal::CanFilter> filters) noexcept {
  if (filters.size() > filters_.size()) return false;
  filter_count_ = filters.size();
  for (std::size_t i = 0; i < filters.size(); ++i) filters_[i] = filters[i];
  return true;
}

hal::BusState SemihostingCan::state() const noexcept {
  return up_ ? hal::BusState::kErrorActive : hal::BusState::kDown;
}

}  // namespace hip::port
