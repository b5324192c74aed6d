// firmware/canopen/bus_load.cpp: the start-up line of bus_load.hpp (snprintf into a caller buffer).
#include "firmware/canopen/bus_load.hpp"

#include <cstdio>

namespace hip::canopen {

std::size_t format_bus_load(const BusLoadInput& in, const BusLoad& load,
                            std::span<char> out) noexcept {
  if (out.empty()) return 0;
  const int n = std::snprintf(
      out.data(), out.size(),
      "bus load: %u drives, %u us period, %u bit/s: cyclic worst case %.0f bits "
      "(%.1f %%, budget %.0f %%: %s; nominal %.0f bits, %.1f %%), with host "
      "traffic %.0f bits (%.1f %%, budget %.0f %%: %s)",
      static_cast<unsigned>(in.drives), static_cast<unsigned>(in.period_us),
      static_cast<unsigned>(in.bitrate), load.worst_bits, load.worst_pct, kCyclicLoadBudgetPct,
      load.worst_pct <= kCyclicLoadBudgetPct ? "ok" : "OVER", load.nominal_bits, load.nominal_pct,
      load.with_host_bits, load.with_host_pct, kWithHostLoadBudgetPct,
      load.with_host_pct <= kWithHostLoadBudgetPct ? "ok" : "OVER");
  if (n < 0) {
    out[0] = '\0';
    return 0;
  }
  return static_cast<std::size_t>(n) < out.size() ? static_cast<std::size_t>(n) : out.size() - 1;
}

}  // namespace hip::canopen
