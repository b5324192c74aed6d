// firmware/control/timing_stats.hpp: cycle timing statistics kept by the control core from
// durations the application measures (the core never reads a clock): per-stage compute time,
// period jitter (actual period minus nominal) and deadline misses. Each quantity keeps count,
// min, max, mean and a fixed-bin histogram for percentiles (p99 is the upper edge of the bin
// where the cumulative count reaches 99 %, so it is exact to one bin width and never low).
// Fixed storage, O(1) per sample (the ODrive task_timer idea: every stage timed, misses counted).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string_view>

namespace hip::control {

// Stages of one cycle as the application measures them (docs/DESIGN.md section 2).
enum class TimingStage : std::uint8_t {
  kReceive = 0,   // SYNC sent -> the three TPDOs collected
  kControl = 1,   // Controller::step
  kTransmit = 2,  // RPDOs queued
  kHost = 3,      // host frames and SDO traffic after the cyclic work
};
inline constexpr std::size_t kTimingStageCount = 4;

constexpr std::string_view timing_stage_name(TimingStage s) noexcept {
  switch (s) {
    case TimingStage::kReceive:
      return "receive";
    case TimingStage::kControl:
      return "control";
    case TimingStage::kTransmit:
      return "transmit";
    case TimingStage::kHost:
      return "host";
  }
  return "unknown";
}

// Statistics of one duration in ns. Histogram bins [k w, (k+1) w), the last one open-ended;
// samples are taken as |value| for the histogram (jitter is signed, its spread is what matters).
template <std::size_t Bins = 64>
class DurationStats {
 public:
  constexpr DurationStats() noexcept = default;
  // track_p99: add() keeps p99's bin, so that p99() is O(1) (for the durations read every
  // cycle); without it p99() scans the histogram (percentile(99, 100): the same value).
  explicit constexpr DurationStats(std::int64_t bin_width_ns, bool track_p99 = true) noexcept
      : width_(bin_width_ns > 0 ? bin_width_ns : 1), track_p99_(track_p99) {}

  void add(std::int64_t v) noexcept {
    ++count_;
    sum_ += v;
    if (v < min_) min_ = v;
    if (v > max_) max_ = v;
    const std::int64_t a = v < 0 ? -v : v;
    // The same quotient in 32 bits when it fits (the MCU divides those in hardware; a 64-bit
    // division is a library call of some hundred instructions, five of them a cycle).
    const std::int64_t bin = (a >> 32) == 0 && (width_ >> 32) == 0
                                 ? static_cast<std::int64_t>(static_cast<std::uint32_t>(a) /
                                                             static_cast<std::uint32_t>(width_))
                                 : a / width_;
    const std::size_t b =
        bin < static_cast<std::int64_t>(Bins) ? static_cast<std::size_t>(bin) : Bins - 1;
    ++hist_[b];
    if (!track_p99_) return;
    // p99's bin follows the samples (at most a few steps a sample, amortized): p99() is then
    // O(1), and the node and the telemetry read it every cycle.
    if (b < p99_bin_) ++below_p99_;
    while (p99_bin_ + 1 < Bins && (below_p99_ + hist_[p99_bin_]) * 100u < 99u * count_) {
      below_p99_ += hist_[p99_bin_];
      ++p99_bin_;
    }
    while (p99_bin_ > 0 && below_p99_ * 100u >= 99u * count_) {
      --p99_bin_;
      below_p99_ -= hist_[p99_bin_];
    }
  }
  void reset() noexcept { *this = DurationStats(width_, track_p99_); }

  std::uint64_t count() const noexcept { return count_; }
  std::int64_t min() const noexcept { return count_ ? min_ : 0; }
  std::int64_t max() const noexcept { return count_ ? max_ : 0; }
  std::int64_t mean() const noexcept {
    return count_ ? sum_ / static_cast<std::int64_t>(count_) : 0;
  }
  std::int64_t bin_width() const noexcept { return width_; }
  const std::array<std::uint32_t, Bins>& histogram() const noexcept { return hist_; }

  // Upper edge of the bin holding quantile num/den (0 < num/den <= 1) of |value|; the last bin
  // reports max. In integers (cum / count >= num / den as cum * den >= num * count): the MCU reads
  // p99 in every cycle and has no double-precision unit.
  std::int64_t percentile(std::uint64_t num, std::uint64_t den) const noexcept {
    if (count_ == 0) return 0;
    const std::uint64_t need = num * count_;
    std::uint64_t cum = 0;
    for (std::size_t k = 0; k < Bins; ++k) {
      cum += hist_[k];
      if (cum * den >= need) {
        if (k == Bins - 1) break;
        return static_cast<std::int64_t>(k + 1) * width_;
      }
    }
    const std::int64_t amax = max_ < 0 ? -max_ : max_, amin = min_ < 0 ? -min_ : min_;
    return amax > amin ? amax : amin;
  }
  // percentile(99, 100), from the bin add() keeps.
  std::int64_t p99() const noexcept {
    if (count_ == 0) return 0;
    if (!track_p99_) return percentile(99, 100);
    if (p99_bin_ + 1 < Bins) return static_cast<std::int64_t>(p99_bin_ + 1) * width_;
    const std::int64_t amax = max_ < 0 ? -max_ : max_, amin = min_ < 0 ? -min_ : min_;
    return amax > amin ? amax : amin;
  }

 private:
  std::int64_t width_ = 10'000;
  bool track_p99_ = true;
  std::uint64_t count_ = 0;
  std::int64_t sum_ = 0;
  std::int64_t min_ = std::numeric_limits<std::int64_t>::max();
  std::int64_t max_ = std::numeric_limits<std::int64_t>::min();
  std::array<std::uint32_t, Bins> hist_{};
  std::size_t p99_bin_ = 0;      // the smallest bin whose cumulative count reaches 99 %
  std::uint64_t below_p99_ = 0;  // the samples in the bins below it
};

// What the application measured for the previous cycle (a cycle cannot time itself before it
// ends, so step k reports cycle k-1). period_ns = 0 marks "no measurement yet".
struct TimingInput {
  std::int64_t period_ns = 0;                              // start(k-1) -> start(k)
  std::array<std::int64_t, kTimingStageCount> stage_ns{};  // durations in cycle k-1
  bool deadline_missed = false;                            // cycle k-1 ended after its deadline
};

class CycleTiming {
 public:
  explicit constexpr CycleTiming(std::int64_t nominal_period_ns = 1'000'000) noexcept
      : nominal_(nominal_period_ns), jitter_(2'000) {
    // The node and the telemetry read the control stage's p99 and the jitter's every cycle; the
    // other stages' only on request.
    for (std::size_t i = 0; i < kTimingStageCount; ++i)
      stage_[i] = DurationStats<>(5'000, i == static_cast<std::size_t>(TimingStage::kControl));
  }

  void add(const TimingInput& in) noexcept {
    if (in.period_ns <= 0) return;
    jitter_.add(in.period_ns - nominal_);
    for (std::size_t i = 0; i < kTimingStageCount; ++i) stage_[i].add(in.stage_ns[i]);
    if (in.deadline_missed) ++misses_;
  }

  std::int64_t nominal_period_ns() const noexcept { return nominal_; }
  const DurationStats<>& jitter() const noexcept { return jitter_; }
  const DurationStats<>& stage(TimingStage s) const noexcept {
    return stage_[static_cast<std::size_t>(s)];
  }
  std::uint64_t deadline_misses() const noexcept { return misses_; }

 private:
  std::int64_t nominal_;
  DurationStats<> jitter_;                                // 2 us bins: 0..126 us, then open-ended
  std::array<DurationStats<>, kTimingStageCount> stage_;  // 5 us bins: 0..315 us
  std::uint64_t misses_ = 0;
};

}  // namespace hip::control
