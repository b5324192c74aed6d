// firmware/port/linux/jitter_report.hpp: the period jitter of the real-time loop, kept as raw
// samples in storage reserved before the loop starts (no allocation in the cycle), summarised
// exactly at exit: median, p99 and max of |period - nominal| and of the wake-up lateness behind
// the absolute deadline, and the deadline misses. Samples beyond the reserved capacity are not
// stored but still count in max and misses.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <vector>

namespace hip::port {

class JitterReport {
 public:
  explicit JitterReport(std::size_t capacity) {
    period_dev_.reserve(capacity);
    late_.reserve(capacity);
  }

  void add(std::int64_t period_dev_ns, std::int64_t late_ns) noexcept {
    const std::int64_t a = period_dev_ns < 0 ? -period_dev_ns : period_dev_ns;
    max_dev_ = std::max(max_dev_, a);
    max_late_ = std::max(max_late_, late_ns);
    ++count_;
    if (period_dev_.size() < period_dev_.capacity()) {
      period_dev_.push_back(a);
      late_.push_back(late_ns);
    }
  }
  void add_misses(std::uint64_t n) noexcept { misses_ += n; }

  // "jitter: N periods, |period - 1 ms| median ... us, p99 ... us, max ... us; wake-up late ...;
  // deadline misses M"
  void print(std::FILE* out, std::uint64_t node_misses) {
    auto pct = [](std::vector<std::int64_t> v, double p) -> double {
      if (v.empty()) return 0;
      const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1));
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
      return static_cast<double>(v[k]) * 1e-3;
    };
    std::fprintf(
        out,
        "hip-firmware: jitter: %llu periods, |period - nominal| median %.1f us, p99 %.1f us, "
        "max %.1f us; wake-up late median %.1f us, p99 %.1f us, max %.1f us; "
        "deadline misses %llu (skipped ticks %llu)\n",
        static_cast<unsigned long long>(count_), pct(period_dev_, 0.5), pct(period_dev_, 0.99),
        static_cast<double>(max_dev_) * 1e-3, pct(late_, 0.5), pct(late_, 0.99),
        static_cast<double>(max_late_) * 1e-3, static_cast<unsigned long long>(node_misses),
        static_cast<unsigned long long>(misses_));
  }

 private:
  std::vector<std::int64_t> period_dev_, late_;
  std::int64_t max_dev_ = 0, max_late_ = 0;
  std::uint64_t count_ = 0, misses_ = 0;
};

}  // namespace hip::port
