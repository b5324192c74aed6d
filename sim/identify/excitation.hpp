// sim/identify/excitation.hpp: the excitation trajectory for identification: per platform axis a
// finite Fourier series (Swevers et al.'s periodic excitation),
//   q_j(t) = q0_j + sum_l [a_jl / (l w) sin(l w t) - b_jl / (l w) (cos(l w t) - 1)],  w = 2 pi / T,
// with a_j1 = -sum_{l>1} a_jl and b_j1 = -sum_{l>1} l b_jl, so that it starts and ends at rest
// (q0, zero rate and acceleration) and repeats exactly: the controller's approach and stop around
// it add nothing, and a run of several periods averages noise.
// Limits: each axis within its workspace range (WorkspaceLimits, with a fraction kept free), the
// singularity margin above a floor, |qdot_j| and |qddot_j| under the controller's motion limits,
// and the nominal model's motor torque under a fraction of the torque limit (room for a model
// that is wrong by tens of percent, and for the PID).
// Optimisation: random coefficients scaled into the limits, then a local search that keeps a
// perturbation when it lowers the base regressor's column-normalised condition number
// (base_parameters.hpp) on the nominal model, sampled over one period. Deterministic in seed.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "firmware/model/parameters.hpp"
#include "firmware/model/workspace.hpp"
#include "sim/identify/base_parameters.hpp"

namespace hip::identify {

struct Excitation {
  double period = 10.0;  // s
  Vec3d q0 = Vec3d::Zero();
  Eigen::Matrix<double, 3, Eigen::Dynamic> a, b;  // rad/s, per axis and harmonic (1-based l)

  int harmonics() const { return static_cast<int>(a.cols()); }
  // Position, rate and acceleration of the platform angles at t (periodic).
  void sample(double t, Vec3d& q, Vec3d& qd, Vec3d& qdd) const;
};

// The range and torque caps are wide enough that the excitation spans the envelope the
// identified model is used in (the paper trajectory's reach and peak motor torque): outside the
// poses and loads it was excited over the fit extrapolates, and the feedforward built from it
// tracks worse there than the conditioning suggests. The torque cap stays at two thirds of the
// controller's torque limit (current limit times k_t), the rest being room for a model tens of
// percent wrong and for the PID.
struct ExcitationLimits {
  model::WorkspaceLimits<double> workspace{};
  double range_fraction = 0.8;    // of each axis's range on the side q0 sits nearest
  double min_margin = 0.25;       // singularity margin (model workspace.hpp)
  double max_velocity = 1.2;      // rad/s per platform axis
  double max_acceleration = 4.8;  // rad/s^2
  double max_motor_torque = 0.3;  // N m at each motor shaft, nominal model
};

// Why e violates the limits (checked every 10 ms over one period), or empty.
std::string check_limits(const Excitation& e, const ExcitationLimits& l,
                         const model::Parameters<double>& nominal);

// The condition number of the base regressor over `points` samples of one period (nominal model).
double excitation_condition(const Excitation& e, const BaseParameters& b,
                            const model::Parameters<double>& nominal, int points = 200);

struct ExcitationSearch {
  double period = 10.0;
  int harmonics = 5;
  int candidates = 40;    // random starts
  int refinements = 150;  // local perturbations of the best
  std::uint64_t seed = 1;
};

// The best excitation found; cond receives its condition number. Throws std::runtime_error if no
// candidate fits the limits.
Excitation optimise_excitation(const BaseParameters& b, const model::Parameters<double>& nominal,
                               const ExcitationLimits& l, const ExcitationSearch& s, double& cond);

// The trajectory as table rows "t,alpha,beta,gamma" every dt over `periods` periods (with a
// header line), the form trajectory_table.hpp and `hipctl run FILE.csv` take.
std::string table_text(const Excitation& e, double dt, int periods = 1);

}  // namespace hip::identify
