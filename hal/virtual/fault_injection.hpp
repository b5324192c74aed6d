// hal/virtual/fault_injection.hpp: what the virtual bus's medium does to a frame in flight.
// A FaultInjector is asked once per transmitted frame and its answer applies to every receiver
// (on a real bus all nodes see the same frame or the same error, ISO 11898-1 error
// signalling). FaultRules is a ready-made, deterministic injector: an ordered list of rules
// ("drop the 3rd to 5th SYNC", "delay every 2nd TPDO of node 1 by 300 us", "flip bit 0 of each
// RPDO's first byte"), with no randomness and no allocation after construction.
// Bus-off and error states are per node and are injected on the endpoint
// (VirtualEndpoint::inject_state), not here.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/can.hpp"

namespace hip::hal {

enum class FaultAction : std::uint8_t {
  kPass,     // deliver unchanged
  kDrop,     // the frame occupies the medium but no receiver gets it
  kDelay,    // receivers get it `delay` later than it would arrive (later frames may overtake it)
  kCorrupt,  // receivers get the payload XORed with `xor_mask` (a corruption the CRC missed)
};

struct FaultDecision {
  FaultAction action = FaultAction::kPass;
  Nanos delay = 0;
  std::array<std::uint8_t, 8> xor_mask{};
};

class FaultInjector {
 public:
  virtual ~FaultInjector() = default;
  // `sender` is the transmitting endpoint's index; `sequence` counts frames on this bus from 0.
  virtual FaultDecision on_transmit(const CanFrame& frame, std::size_t sender,
                                    std::uint64_t sequence) noexcept = 0;
};

// One rule: among the frames that match `match`, skip the first `after`, then act on every
// `period`-th one, `count` times in total (0 = without end).
struct FaultRule {
  CanFilter match{};  // mask 0 matches every frame of the chosen id kind; set match_ext = false for
                      // both kinds
  FaultDecision decision{};
  std::uint32_t after = 0;
  std::uint32_t period = 1;
  std::uint32_t count = 0;
};

class FaultRules final : public FaultInjector {
 public:
  static constexpr std::size_t kMaxRules = 16;

  // Returns false when the table is full or the rule is meaningless (period 0).
  bool add(const FaultRule& rule) noexcept;
  void clear() noexcept { size_ = 0; }
  std::size_t size() const noexcept { return size_; }
  // Frames the rule at `index` has acted on so far.
  std::uint32_t applied(std::size_t index) const noexcept;

  // The first rule that fires decides; a frame no rule fires on passes.
  FaultDecision on_transmit(const CanFrame& frame, std::size_t sender,
                            std::uint64_t sequence) noexcept override;

 private:
  struct State {
    FaultRule rule;
    std::uint32_t seen = 0;
    std::uint32_t applied = 0;
  };
  std::array<State, kMaxRules> rules_{};
  std::size_t size_ = 0;
};

}  // namespace hip::hal
