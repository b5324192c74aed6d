// firmware/port/linux/feedback_timing.hpp: when the drives' feedback arrives, measured on the
// firmware's own bus. A decorator around the port's hal::CanBus (the node sees no difference):
// each SYNC the node sends starts a cycle; each cyclic TPDO (TPDO1, CiA 301 COB-ID 0x180 + node)
// that the node receives is timed twice against that SYNC: when the kernel queued it on our
// socket (the frame's receive stamp: how long the drives took to answer) and when the node read
// it (the stamp plus our own wake-up). TPDOs read after the collection deadline count as late
// (the node then treats that drive's feedback as missing for the cycle). It tells a late drive
// from a late controller when feedback_missing faults; it is printed at exit next to the jitter
// report.
// Samples go into storage reserved before the loop (no allocation in the cycle); beyond the
// capacity they still count in max and late.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "firmware/canopen/cia301.hpp"
#include "hal/can.hpp"
#include "hal/clock.hpp"

namespace hip::port {

class FeedbackTimingBus final : public hal::CanBus {
 public:
  FeedbackTimingBus(hal::CanBus& inner, const hal::Clock& clock, hal::Nanos collect_offset,
                    std::size_t capacity)
      : inner_(inner), clock_(clock), collect_offset_(collect_offset) {
    answered_.reserve(capacity);
    read_.reserve(capacity);
  }

  hal::SendStatus send(const hal::CanFrame& frame) noexcept override {
    if (frame.id == canopen::cob::kSync && !frame.rtr) {
      t_sync_ = clock_.now();
      ++syncs_;
    }
    return inner_.send(frame);
  }

  hal::RecvResult receive(hal::CanFrame& out, hal::Nanos deadline) noexcept override {
    const hal::RecvResult r = inner_.receive(out, deadline);
    if (r.status == hal::RecvStatus::kFrame && t_sync_ != 0 && !out.rtr && out.id > 0x180u &&
        out.id <= 0x180u + canopen::kMaxNodeId) {
      const hal::Nanos now = clock_.now();
      const hal::Nanos read = now - t_sync_;
      const hal::Nanos answered = out.timestamp != 0 ? out.timestamp - t_sync_ : read;
      ++tpdos_;
      max_answered_ = std::max(max_answered_, answered);
      max_read_ = std::max(max_read_, read);
      if (read > collect_offset_) ++late_;
      if (answered > collect_offset_) ++late_answered_;
      if (answered_.size() < answered_.capacity()) {
        answered_.push_back(answered);
        read_.push_back(read);
      }
    }
    return r;
  }

  bool set_filters(std::span<const hal::CanFilter> filters) noexcept override {
    return inner_.set_filters(filters);
  }
  hal::BusState state() const noexcept override { return inner_.state(); }
  std::string_view name() const noexcept override { return inner_.name(); }

  // "feedback: N TPDOs after M SYNCs; answered (queued on our socket) after the SYNC median ...;
  // read by the node median ...; L read after the X us collection deadline (of them A answered
  // late)"
  void print(std::FILE* out) const {
    auto pct = [](std::vector<hal::Nanos> v, double p) -> double {
      if (v.empty()) return 0;
      const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1));
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
      return static_cast<double>(v[k]) * 1e-3;
    };
    std::fprintf(out,
                 "hip-firmware: feedback: %llu TPDOs after %llu SYNCs; answered (queued on our "
                 "socket) after "
                 "the SYNC median %.1f us, p99 %.1f us, max %.1f us; read by the node median %.1f "
                 "us, p99 %.1f us, "
                 "max %.1f us; %llu read after the %.0f us collection deadline (%llu of them "
                 "answered late)\n",
                 static_cast<unsigned long long>(tpdos_), static_cast<unsigned long long>(syncs_),
                 pct(answered_, 0.5), pct(answered_, 0.99),
                 static_cast<double>(max_answered_) * 1e-3, pct(read_, 0.5), pct(read_, 0.99),
                 static_cast<double>(max_read_) * 1e-3, static_cast<unsigned long long>(late_),
                 static_cast<double>(collect_offset_) * 1e-3,
                 static_cast<unsigned long long>(late_answered_));
  }

 private:
  hal::CanBus& inner_;
  const hal::Clock& clock_;
  hal::Nanos collect_offset_;
  hal::Nanos t_sync_ = 0;
  std::vector<hal::Nanos> answered_, read_;
  hal::Nanos max_answered_ = 0, max_read_ = 0;
  std::uint64_t syncs_ = 0, tpdos_ = 0, late_ = 0, late_answered_ = 0;
};

}  // namespace hip::port
