// sim/epos/profile_position_setpoints.cpp: see profile_position_setpoints.hpp.
#include "sim/epos/profile_position_setpoints.hpp"

#include "firmware/canopen/cia402.hpp"

namespace hip::sim::epos {

namespace cw = canopen::cia402::cw;

void ProfilePositionSetPoints::reset(std::int64_t position) noexcept {
  active_ = position;
  pending_.reset();
  requested_ = false;
  acknowledged_ = false;
}

void ProfilePositionSetPoints::update(std::uint16_t controlword, std::int32_t target,
                                      std::int64_t position, bool move_ended) noexcept {
  if (move_ended && pending_) {
    active_ = *pending_;
    pending_.reset();
    move_ended = false;
  }
  const bool new_set_point = controlword & cw::kNewSetPoint;
  if (new_set_point && !previous_new_set_point_) requested_ = true;
  previous_new_set_point_ = new_set_point;
  if (!new_set_point) {
    requested_ = false;
    acknowledged_ = false;
  }
  const bool immediately = controlword & cw::kChangeSetImmediately;
  if (!requested_ || (!immediately && !move_ended && pending_)) return;

  const std::int64_t preceding = pending_ ? *pending_ : active_;
  const std::int64_t absolute =
      controlword & cw::kRelative
          ? preceding + target
          : position + static_cast<std::int32_t>(static_cast<std::uint32_t>(target) -
                                                 static_cast<std::uint32_t>(position));
  if (immediately || move_ended) {
    active_ = absolute;
    pending_.reset();
  } else {
    pending_ = absolute;
  }
  requested_ = false;
  acknowledged_ = true;
}

}  // namespace hip::sim::epos
