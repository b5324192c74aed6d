// firmware/port/stm32f405/selftest/selftest_scenario.hpp: the self-test the MCU image runs under
// QEMU (in float, from the 1 kHz tick) and the host test runs in double: the cycle under test
// (cycle_under_test.hpp) closed around a compiled-in plant stand-in, recording the state every
// kRecordEvery steps so the two runs can be compared record by record.
//
// Plant stand-in: the model's rigid-body mechanism (dynamics.hpp) plus the reflected rotor
// inertia and friction of each drive, driven by the motor torques,
//   (Mass + n^2 J_r) thetaddot = n eta tau_m - n (b n thetadot + c tanh(n thetadot / w_c))
//                                - bias(theta, q, thetadot),
// integrated by semi-implicit Euler in kSubsteps substeps per cycle, with q from the forward
// kinematics (Newton from the previous q). Coulomb friction is smoothed (w_c = 0.05 rad/s) so
// float and double stay comparable; its discontinuous form would make the comparison measure
// only where each precision happens to cross zero speed.
#pragma once

#include <cmath>
#include <cstdint>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/kinematics.hpp"
#include "firmware/port/stm32f405/selftest/cycle_under_test.hpp"

namespace hip::port::selftest {

inline constexpr std::uint32_t kSteps = 3000;       // 3 s of motion at 1 kHz
inline constexpr std::uint32_t kRecordEvery = 250;  // one record per 250 steps (12 in all)
inline constexpr int kSubsteps = 2;                 // plant steps per cycle (500 us each)

template <typename S>
class PlantStandIn {
 public:
  PlantStandIn() : p_(model::default_parameters<S>()) {}

  const Vec3<S>& theta() const { return theta_; }
  const Vec3<S>& thetadot() const { return thetadot_; }
  const Vec3<S>& q() const { return q_; }
  model::KinStatus status() const { return status_; }

  // Advances one cycle period under constant motor torques tau.
  void advance(const Vec3<S>& tau, S period) {
    using std::tanh;
    const S h = period / S(kSubsteps);
    for (int s = 0; s < kSubsteps; ++s) {
      Vec3<S> drive;
      for (int i = 0; i < 3; ++i) {
        const model::Drive<S>& d = p_.drive[static_cast<std::size_t>(i)];
        const S motor_speed = d.gear_ratio * thetadot_(i);
        const S friction = d.viscous * motor_speed + d.coulomb * tanh(motor_speed / S(0.05));
        drive(i) = d.gear_ratio * (d.gear_efficiency * tau(i) - friction);
      }
      const Mat3 mass = model::mass_matrix_with_rotors(p_, theta_, q_);
      const Vec3<S> rhs = drive - model::bias_torques(p_, theta_, q_, thetadot_);
      const Vec3<S> thetaddot = mass.llt().solve(rhs);
      thetadot_ += h * thetaddot;
      theta_ += h * thetadot_;
      const model::FkResult<S> fk = model::forward_kinematics(theta_, q_);
      if (fk.status != model::KinStatus::kOk) status_ = fk.status;
      q_ = fk.q;
    }
  }

 private:
  using Mat3 = model::Mat3<S>;
  model::Parameters<S> p_;
  Vec3<S> theta_ = Vec3<S>::Zero();
  Vec3<S> thetadot_ = Vec3<S>::Zero();
  Vec3<S> q_ = Vec3<S>::Zero();
  model::KinStatus status_ = model::KinStatus::kOk;
};

// What both runs print/compare every kRecordEvery steps (and at the end).
template <typename S>
struct Record {
  std::uint32_t step = 0;
  Vec3<S> theta = Vec3<S>::Zero();
  Vec3<S> q = Vec3<S>::Zero();
  Vec3<S> tau = Vec3<S>::Zero();
  S max_tracking_error = S(0);     // max over steps so far of max_i |theta_d_i - theta_i|, rad
  std::uint32_t cycle_faults = 0;  // steps whose cycle status was not kOk
};

// Cycle: the cycle under test (default: cycle_under_test.hpp's choice).
template <typename S, template <typename> class Cycle = CycleUnderTest>
class SelfTest {
 public:
  SelfTest() { cycle_.reset(plant_.theta()); }

  // One 1 kHz cycle: the cycle under test on the plant's current angles, then the plant.
  // Split in two so the MCU can time the cycle alone.
  CycleOutput<S> run_cycle() {
    CycleInput<S> in;
    in.step = step_;
    in.theta = plant_.theta();
    last_ = cycle_.step(in);
    return last_;
  }

  // Returns true when this step completes a record (read it with record()).
  bool advance_plant() {
    using std::abs;
    if (last_.status != CycleStatus::kOk) ++faults_;
    const S err = (last_.theta_d - plant_.theta()).cwiseAbs().maxCoeff();
    if (step_ > 0 && err > max_err_) max_err_ = err;  // step 0: the reference is at rest at home
    plant_.advance(last_.tau, S(kCyclePeriodS));
    ++step_;
    return step_ % kRecordEvery == 0;
  }

  bool done() const { return step_ >= kSteps; }
  std::uint32_t step() const { return step_; }
  model::KinStatus plant_status() const { return plant_.status(); }

  Record<S> record() const {
    return {step_, plant_.theta(), plant_.q(), last_.tau, max_err_, faults_};
  }

 private:
  PlantStandIn<S> plant_{};
  Cycle<S> cycle_{};
  CycleOutput<S> last_{};
  std::uint32_t step_ = 0;
  S max_err_ = S(0);
  std::uint32_t faults_ = 0;
};

}  // namespace hip::port::selftest
