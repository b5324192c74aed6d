// sim/runner/torque_override.hpp: test access at the CANopen edge of the lockstep runs. It sits
// between the controller node and its bus port and, while set, replaces the target torque in
// each drive's cyclic torque RPDO with a fixed motor-shaft torque (N*m), encoded exactly as the
// master encodes it (canopen::torque_to_permille of the motor-shaft torque). The
// control core still runs and still requests the CiA 402 states; like the master, the override
// puts a torque only into the RPDO of a drive in Operation enabled (otherwise the master's zero
// goes out). Used by the sign-convention and workspace tests; never set in a normal run.
// Requires the minimal CST layout's cyclic RPDO (target torque alone, pdo_layout.hpp).
#pragma once

#include <array>
#include <span>
#include <stdexcept>

#include "firmware/canopen/canopen_master.hpp"
#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/epos4_objects.hpp"
#include "firmware/canopen/pdo_codec.hpp"
#include "firmware/canopen/units.hpp"
#include "hal/can.hpp"

namespace hip::sim::runner {

class TorqueOverrideBus final : public hal::CanBus {
 public:
  TorqueOverrideBus(hal::CanBus& inner, const canopen::MasterConfig& mc) : inner_(inner), cfg_(mc) {
    const auto& l = cfg_.drive_params.layout;  // the copy: channel_ points into it
    for (std::size_t c = 0; c < l.rpdo_count; ++c) {
      const auto& ch = l.rpdo[c];
      if (ch.cyclic() && ch.mapping.count == 1 &&
          ch.mapping.entries[0].object == canopen::od::kTargetTorque)
        channel_ = &ch;
    }
    for (std::size_t i = 0; i < 3; ++i) {
      units_[i] = mc.drives[i].units;
      units_[i].rated_torque = 1e-6 * mc.drive_params.rated_torque_uNm();
    }
  }
  void attach(const canopen::CanopenMaster& m) noexcept { master_ = &m; }

  void set(const std::array<double, 3>& motor_tau) {
    if (channel_ == nullptr)
      throw std::invalid_argument(
          "torque override: the PDO layout has no cyclic target-torque-only RPDO");
    tau_ = motor_tau;
    active_ = true;
  }
  void clear() noexcept { active_ = false; }

  hal::SendStatus send(const hal::CanFrame& f) noexcept override {
    if (!active_ || master_ == nullptr) return inner_.send(f);
    for (std::size_t i = 0; i < 3 && i < cfg_.drive_count; ++i) {
      if (f.id != canopen::cob::rpdo(channel_->number, cfg_.drives[i].node)) continue;
      if (master_->feedback(i).state != canopen::cia402::State::kOperationEnabled) break;
      canopen::RpdoValues v{};
      v.target_torque = canopen::torque_to_permille(tau_[i], units_[i]);
      hal::CanFrame g{};
      g.id = f.id;
      if (canopen::encode_rpdo(channel_->mapping, v, g) != canopen::PdoStatus::kOk) break;
      g.timestamp = f.timestamp;
      return inner_.send(g);
    }
    return inner_.send(f);
  }
  hal::RecvResult receive(hal::CanFrame& out, hal::Nanos deadline) noexcept override {
    return inner_.receive(out, deadline);
  }
  bool set_filters(std::span<const hal::CanFilter> f) noexcept override {
    return inner_.set_filters(f);
  }
  hal::BusState state() const noexcept override { return inner_.state(); }
  std::string_view name() const noexcept override { return inner_.name(); }

 private:
  hal::CanBus& inner_;
  canopen::MasterConfig cfg_;
  const canopen::PdoChannel* channel_ = nullptr;
  std::array<canopen::AxisUnits<double>, 3> units_{};
  const canopen::CanopenMaster* master_ = nullptr;
  std::array<double, 3> tau_{};
  bool active_ = false;
};

}  // namespace hip::sim::runner
