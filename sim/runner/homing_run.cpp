// sim/runner/homing_run.cpp: see homing_run.hpp.
#include "sim/runner/homing_run.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include "firmware/model/kinematics.hpp"

namespace hip::sim::runner {
namespace {

// splitmix64: a fixed, portable sequence for the seed (std's distributions are not portable).
std::uint64_t next(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double uniform(std::uint64_t& s) { return static_cast<double>(next(s) >> 11) * 0x1.0p-53; }

}  // namespace

Eigen::Vector3d unknown_start_pose(std::uint64_t seed, const model::HomingParameters<double>& h,
                                   double margin) {
  std::uint64_t s = seed;
  model::Vec3<double> theta;
  for (std::size_t i = 0; i < 3; ++i) {
    const double lo = h.stops.lower[i] + margin, hi = h.stops.upper[i] - margin;
    theta(static_cast<int>(i)) = lo + (hi - lo) * uniform(s);
  }
  const auto fk = model::forward_kinematics<double>(theta, model::Vec3<double>::Zero(), 50);
  if (fk.status != model::KinStatus::kOk)
    throw std::runtime_error("unknown start: no pose for the drawn angles");
  return fk.q;
}

void use_unknown_start(LockstepOptions& o, std::uint64_t seed,
                       const model::HomingParameters<double>& h) {
  o.q0 = unknown_start_pose(seed, h);
  o.offsets_unknown = true;
  o.homing = h;
  o.plant.stops = PinStops{true, h.stops.lower, h.stops.upper, h.stops.stiffness, h.stops.damping};
  o.plant.encoder_index_angle = h.index_angle;
  const auto ik = model::inverse_kinematics<double>(o.q0);
  const int cpr = o.plant_parameters.encoder.counts_per_turn;
  for (std::size_t i = 0; i < 3; ++i) {
    const double motor = o.plant_parameters.drive[i].gear_ratio * ik.theta(static_cast<int>(i));
    const EncoderConfig at_zero{cpr, 0, 0.0};
    o.plant.encoder_index_offset[i] = -QuadratureEncoder::counts_for(at_zero, motor);
  }
}

HomingFigures homing_figures(LockstepRunner& runner) {
  HomingFigures f;
  const app::HomingSequence& seq = runner.node().homing();
  f.homing_time_s = static_cast<double>(seq.finished() - seq.started()) * 1e-9;
  for (std::size_t i = 0; i < 3; ++i) {
    const int a = static_cast<int>(i);
    // The drive's counter minus the plant's encoder is the drive's shift; the encoder reads its
    // index offset at theta = 0, so the true zero in the drive's counter is that plus the shift.
    const QuadratureEncoder& e = runner.plant().encoder(a);
    const std::int64_t shift = runner.drive(a).position_counts() - e.counts();
    const std::int64_t true_zero = shift + e.config().index_offset;
    f.error_counts[i] = runner.node().master().units(i).zero_offset - true_zero;
    f.home_error_counts =
        std::max<std::int64_t>(f.home_error_counts, std::llabs(f.error_counts[i]));
  }
  return f;
}

}  // namespace hip::sim::runner
