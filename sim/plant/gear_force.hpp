// sim/plant/gear_force.hpp: the gear's loss and the shaft friction of the three motors as one
// Simbody custom force on the proximal pins (plant.hpp states the gear model).
// Internal to sim/plant; only files compiled as C++17 include it (Simbody's headers).
#pragma once

#include <Simbody.h>

#include <array>
#include <cmath>

#include "sim/plant/friction.hpp"
#include "sim/plant/pin_stop.hpp"

namespace hip::sim {

// The gear's loss and the smooth shaft friction of the three motors, evaluated continuously from
// the pin speeds so that the integrator sees them as the smooth velocity-dependent forces they are
// (sampling them per exchange step would turn their ~1 ms time constants into a stiff ZOH error).
// The discrete force on each proximal pin is the loss-free gear torque N tau_motor; this adds
//   N tau_motor (eta^flow - 1) - N f(omega_motor) / eta,
// flow = sign(tau_motor) tanh(omega_motor / omega_s): +1 motor drives the load (link gets N eta
// tau), -1 load drives the motor (N tau / eta), continuous through 0, loss-free at standstill
// (a held load is then inside the real gear's static friction band instead of chattering between
// eta and 1/eta); friction always takes power from the load, so the gear's loss adds to it.
// GearAndFriction's torque on one proximal pin beyond the loss-free gear torque `ideal` = N
// tau_motor. GearAndFriction adds the stops' contact (pin_stop.hpp) on the same pins.
inline double gear_loss_and_friction(double ideal, double omega_motor,
                                     const ShaftFriction& friction, double ratio,
                                     double efficiency) {
  double t = -ratio / efficiency * friction_torque(friction, omega_motor);
  if (efficiency != 1.0) {
    const double sign = ideal > 0.0 ? 1.0 : (ideal < 0.0 ? -1.0 : 0.0);
    const double flow = sign * std::tanh(omega_motor / friction.smoothing_speed);
    t += ideal * (std::pow(efficiency, flow) - 1.0);
  }
  return t;
}

class GearAndFriction : public SimTK::Force::Custom::Implementation {
 public:
  GearAndFriction(std::array<SimTK::MobilizedBody, 3> proximal,
                  SimTK::Force::DiscreteForces gear_torques, std::array<ShaftFriction, 3> friction,
                  std::array<double, 3> ratio, std::array<double, 3> efficiency,
                  PinStops stops = {})
      : proximal_(proximal),
        gear_torques_(gear_torques),
        friction_(friction),
        ratio_(ratio),
        efficiency_(efficiency),
        stops_(stops) {}

  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>&,
                 SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector& mobility_forces) const override {
    for (std::size_t i = 0; i < 3; ++i) {
      const double omega_motor = ratio_[i] * proximal_[i].getOneU(s, 0);
      const double ideal = efficiency_[i] != 1.0 ? gear_torques_.getOneMobilityForce(
                                                       s, proximal_[i], SimTK::MobilizerUIndex(0))
                                                 : 0.0;
      double t =
          gear_loss_and_friction(ideal, omega_motor, friction_[i], ratio_[i], efficiency_[i]);
      if (stops_.enabled)
        t += stop_torque(stops_, i, proximal_[i].getOneQ(s, 0), proximal_[i].getOneU(s, 0));
      proximal_[i].applyOneMobilityForce(s, SimTK::MobilizerUIndex(0), t, mobility_forces);
    }
  }
  SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0.0; }

 private:
  std::array<SimTK::MobilizedBody, 3> proximal_;
  SimTK::Force::DiscreteForces gear_torques_;
  std::array<ShaftFriction, 3> friction_;
  std::array<double, 3> ratio_;
  std::array<double, 3> efficiency_;
  PinStops stops_;
};

}  // namespace hip::sim
