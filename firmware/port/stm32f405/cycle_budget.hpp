// firmware/port/stm32f405/cycle_budget.hpp: the cost of every pass of the main loop
// (main_loop.hpp: wake-up at the tick to the end of the logging after the feed) over a whole
// session, by what the controller was doing: its mode, or "planning" while a commanded motion is
// planned and checked (Controller::planning). Count, sum and maximum per kind, and one histogram
// of all passes for the 99th percentile (the upper edge of the bin where the cumulative count
// reaches 99 %, so it is exact to one bin width and never low). Integer only, fixed storage,
// O(1) per pass. The port logs it (MainLoop::log_budget) whenever the controller comes back to
// ready from driving; tests/mcu/check_cycle_budget.py reads that line.
//
// The figures are SysTick nanoseconds (SysTickClock). On a board they are core clocks x 1e9 /
// HCLK; under QEMU with -icount shift=0 the script converts them to instructions.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "firmware/control/mode_machine.hpp"
#include "hal/clock.hpp"

namespace hip::port {

class CycleBudget {
 public:
  static constexpr std::uint32_t kBinNs = 1'000;
  static constexpr std::size_t kBins = 512;  // 0..511 us, the last bin open-ended
  static constexpr std::size_t kKinds = 8;   // the modes (control::Mode), then planning
  static constexpr std::size_t kPlanning = kKinds - 1;

  struct Kind {
    std::uint32_t passes = 0;
    std::uint64_t total_ns = 0;
    std::uint32_t max_ns = 0;
  };

  static constexpr std::size_t kind_of(control::Mode mode, bool planning) noexcept {
    const auto m = static_cast<std::size_t>(mode);
    return planning || m >= kPlanning ? kPlanning : m;
  }

  static constexpr std::string_view kind_name(std::size_t k) noexcept {
    return k == kPlanning ? std::string_view("planning")
                          : control::mode_name(static_cast<control::Mode>(k));
  }

  void add(std::size_t kind, hal::Nanos cost) noexcept {
    const std::uint32_t ns = cost <= 0             ? 0u
                             : cost >= 0xFFFF'FFFF ? 0xFFFF'FFFFu
                                                   : static_cast<std::uint32_t>(cost);
    Kind& k = kinds_[kind < kKinds ? kind : kPlanning];
    ++k.passes;
    k.total_ns += ns;
    if (ns > k.max_ns) k.max_ns = ns;
    if (ns >= max_ns_) {
      max_ns_ = ns;
      worst_ = kind;
    }
    ++passes_;
    total_ns_ += ns;
    const std::uint32_t bin = ns / kBinNs;
    ++hist_[bin < kBins ? bin : kBins - 1];
  }

  std::uint32_t passes() const noexcept { return passes_; }
  std::uint32_t max_ns() const noexcept { return max_ns_; }
  std::uint32_t mean_ns() const noexcept {
    return passes_ ? static_cast<std::uint32_t>(total_ns_ / passes_) : 0u;
  }
  std::size_t worst_kind() const noexcept { return worst_; }
  const Kind& kind(std::size_t k) const noexcept { return kinds_[k]; }

  std::uint32_t p99_ns() const noexcept {
    if (passes_ == 0) return 0;
    const std::uint64_t need = std::uint64_t{passes_} * 99u;
    std::uint64_t cum = 0;
    for (std::size_t b = 0; b + 1 < kBins; ++b) {
      cum += hist_[b];
      if (cum * 100u >= need) return static_cast<std::uint32_t>((b + 1) * kBinNs);
    }
    return max_ns_;
  }

 private:
  std::array<Kind, kKinds> kinds_{};
  std::array<std::uint32_t, kBins> hist_{};
  std::uint64_t total_ns_ = 0;
  std::uint32_t passes_ = 0, max_ns_ = 0;
  std::size_t worst_ = 0;
};

}  // namespace hip::port
