// sim/identify/base_parameters.hpp: the identifiable combinations of phi (regressor.hpp), found
// numerically: Y stacked at random states of the workspace, columns scaled to the parameters'
// magnitudes, QR with column pivoting (Gautier's method). The rank r is the number of base
// parameters; the pivoted first r columns Y_1 are independent and the rest satisfy
// Y_2 = Y_1 K, so Y phi = Y_1 beta with beta = phi_1 + K phi_2 = T phi.
// Columns that never move the torque (a proximal link's first moment along its own axis, most of
// the platform's inertia that the loop closure carries as a whole) and collinear groups (a link's
// inertia about its axis and its motor's rotor inertia at 1:1) end up in phi_2.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "firmware/model/parameters.hpp"
#include "sim/identify/regressor.hpp"

namespace hip::identify {

struct BaseParameters {
  int rank = 0;
  std::vector<int> base;  // indices into phi of the base columns, in pivot order
  Eigen::MatrixXd T;      // rank x kParameterCount: beta = T phi (units of phi[base[k]])
  ParamVector scale = ParamVector::Ones();  // the column scaling used (parameter_scale)
  KnownConstants known{};

  Eigen::VectorXd beta_of(const ParamVector& phi) const { return T * phi; }
  // "distal_1.Izz + 0.5 proximal_1.Ixx + ..." (terms below 1e-9 of the largest left out).
  std::string description(int k) const;
};

// From `samples` random states (poses within |q_j| <= 0.6 rad and a singularity margin of 0.2,
// rates up to 1.5 rad/s, accelerations up to 6 rad/s^2), deterministic in seed.
BaseParameters find_base_parameters(const model::Parameters<double>& nominal, int samples = 400,
                                    std::uint64_t seed = 1);

// Rows of the base regressor Y_1 for a stack of full regressor rows.
Eigen::MatrixXd base_columns(const BaseParameters& b, const Eigen::MatrixXd& y_full);

// The 2-norm condition number of a regressor after scaling each column to unit norm (the figure
// that does not depend on the parameters' units).
double column_normalised_condition(const Eigen::MatrixXd& y);

}  // namespace hip::identify
