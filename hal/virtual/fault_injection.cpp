// hal/virtual/fault_injection.cpp: the rule table of FaultRules (see the header).
#include "hal/virtual/fault_injection.hpp"

namespace hip::hal {

bool FaultRules::add(const FaultRule& rule) noexcept {
  if (size_ == kMaxRules || rule.period == 0) return false;
  rules_[size_++] = State{rule, 0, 0};
  return true;
}

std::uint32_t FaultRules::applied(std::size_t index) const noexcept {
  return index < size_ ? rules_[index].applied : 0;
}

FaultDecision FaultRules::on_transmit(const CanFrame& frame, std::size_t /*sender*/,
                                      std::uint64_t /*sequence*/) noexcept {
  for (std::size_t i = 0; i < size_; ++i) {
    State& s = rules_[i];
    if (!filter_matches(s.rule.match, frame)) continue;
    const std::uint32_t n = s.seen++;  // this frame is the n-th match (from 0)
    if (n < s.rule.after) continue;
    if (s.rule.count != 0 && s.applied >= s.rule.count) continue;
    if ((n - s.rule.after) % s.rule.period != 0) continue;
    ++s.applied;
    return s.rule.decision;
  }
  return FaultDecision{};
}

}  // namespace hip::hal
