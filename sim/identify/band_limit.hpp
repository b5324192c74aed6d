// sim/identify/band_limit.hpp: the fit's rows low-passed to the excitation's band (parallel
// filtering, Gautier's "filtrage parallele"): the regressor rows and the measured torques of a
// time series pass through the same zero-phase FIR low-pass and are then decimated. Since the
// model is linear in the parameters, Y phi = tau sample by sample implies F(Y) phi = F(tau) for
// any linear filter F, so nothing is lost but what lies above the cut-off; there the recorded
// torque holds the closed loop's ripple (the PID acting on the encoder's counts, tens of hertz)
// that no state the encoder resolves accounts for, and which would otherwise weigh in the fit as
// noise. Filtering the rows, not the states, keeps the Coulomb term's switch at a reversal exact:
// sign(thetadot) is taken sample by sample and then filtered like the torque it produces.
// The filter: a Hann-windowed sinc of cut-off fc over one period of fc on each side
// (half-length L = round(fs / fc) samples), normalised to unit gain at 0 Hz; the first and last
// L samples, where the window would run off the series, are dropped. The decimation keeps every
// floor(fs / (2.5 fc))-th: a rate of 2.5 fc, the cut-off at 0.8 of the new Nyquist frequency
// (Gautier's decimation). Rows closer than that carry the same band-limited information again;
// kept, they would count it several times, shrinking the residual's degrees of freedom and the
// standard deviations, and outweighing the fit's prior (fit.hpp) by the oversampling factor.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace hip::identify {

struct BandLimitedRows {
  Eigen::MatrixXd y;  // 3 rows per kept sample (axes interleaved, as the input)
  Eigen::VectorXd tau;
  std::vector<double> t;  // s, the kept samples' times
};

// y: 3 n rows (row 3 s + i is axis i of sample s), tau: 3 n, t: n evenly spaced times (a
// recording's stamps may jitter; the median step is the period). Throws std::invalid_argument
// naming the problem: sizes differ, time not increasing or a gap (a step over 1.5 x the median),
// a cut-off that leaves fewer than 2.5 samples per cut-off period, or a series shorter than two
// windows.
BandLimitedRows band_limit(const Eigen::MatrixXd& y, const Eigen::VectorXd& tau,
                           const std::vector<double>& t, double cutoff_hz);

}  // namespace hip::identify
