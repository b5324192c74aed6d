// sim/epos/profile_position_setpoints.hpp: the set-point handshake of profile position mode
// (CiA 402-2 section 12.2, controlword bits 4-6, statusword bit 12), kept apart from the
// trajectory it feeds (trapezoidal_profile.hpp).
//
//   bit 4 new set-point: a rising edge asks the drive to take 607A; it answers with bit 12
//         (set-point acknowledge) and drops bit 12 once bit 4 is low again and it can take another.
//   bit 5 change set immediately: 1 = the new set-point replaces the one being run; 0 = it waits
//         in a one-deep buffer until the running move has ended (bit 12 stays set while it is
//         full, and a further request waits for it to empty).
//   bit 6 relative: 607A is added to the preceding target (CiA 402 60F2 default), else absolute.
//
// Absolute targets are 32-bit positions: they are unwrapped to the turn count nearest the actual
// position, as CSP targets are (epos4_drive.cpp).
#pragma once

#include <cstdint>
#include <optional>

namespace hip::sim::epos {

class ProfilePositionSetPoints {
 public:
  // Entering PP (enable, mode switch, end of a stop): no move; the target is where the shaft is.
  void reset(std::int64_t position) noexcept;
  // Once per cycle with the controlword, 607A, the unwrapped actual position and whether the
  // running move has ended (the profile rests on the active target).
  void update(std::uint16_t controlword, std::int32_t target, std::int64_t position,
              bool move_ended) noexcept;

  std::int64_t active_target() const noexcept { return active_; }
  bool buffered() const noexcept { return pending_.has_value(); }
  bool acknowledge() const noexcept { return acknowledged_ || pending_.has_value(); }

 private:
  std::int64_t active_ = 0;
  std::optional<std::int64_t> pending_;
  bool previous_new_set_point_ = false;
  bool requested_ = false;     // a rising edge of bit 4 not yet taken
  bool acknowledged_ = false;  // taken; cleared when bit 4 goes low
};

}  // namespace hip::sim::epos
