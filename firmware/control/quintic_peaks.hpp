// firmware/control/quintic_peaks.hpp: the exact peaks of |qdot| and |qddot| of one quintic
// segment (trajectory_quintic.hpp) over its whole duration, for the planner's limit check.
//
// Per axis, q(t) = c0 + c1 t + ... + c5 t^5 on [0, T]:
//   qddot(t) = 2 c2 + 6 c3 t + 12 c4 t^2 + 20 c5 t^3 (a cubic) peaks at an end or where the jerk
//   6 c3 + 24 c4 t + 60 c5 t^2 (a quadratic) is zero: closed form, one square root;
//   qdot(t) peaks at an end or where qddot is zero. Split at the jerk roots and at qddot's
//   inflection point, [0, T] falls into at most 4 pieces on which qddot is monotone and of one
//   convexity, each holding at most one root, bracketed by a sign change. Newton's iteration from
//   the end that satisfies Fourier's condition approaches that root from one side and never
//   leaves the piece; the chord from the last iterate to the other end lies beyond the root.
// The velocity peak returned for a piece is |qdot(x)| + |qddot(x)| |chord - x|, x the last
// iterate: qddot is monotone between x and the root t* and zero at t*, so
// |qdot(t*) - qdot(x)| <= |qddot(x)| |t* - x|. The peak is therefore never below the true one (up
// to rounding) even where the iteration stops at kPeakNewtonSteps, and exact to rounding once it
// converged (on random segments 12 steps converge in all but about 1 piece in 10^5).
//
// Bound, per segment (3 axes): 3 square roots, at most 3 x 3 x kPeakNewtonSteps Newton steps (one
// cubic, one quadratic and one division each) and 3 x 5 quartic and cubic evaluations at the
// breakpoints: a fixed number of floating-point operations, under 1,500, whatever the segment.
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>

namespace hip::control {

inline constexpr int kPeakNewtonSteps = 12;  // per bracketed root

template <typename S>
struct QuinticPeaks {
  S velocity = S(0);      // max over [0, T] and the axes of |qdot|, rad/s
  S acceleration = S(0);  // max of |qddot|, rad/s^2
};

// One axis: c = (c0 .. c5). Written for any floating type; no allocation, no branch on data
// beyond the root bracketing.
template <typename S>
QuinticPeaks<S> quintic_axis_peaks(const S (&c)[6], S T) noexcept {
  const S v0 = c[1], v1 = S(2) * c[2], v2 = S(3) * c[3], v3 = S(4) * c[4], v4 = S(5) * c[5];
  const S a0 = S(2) * c[2], a1 = S(6) * c[3], a2 = S(12) * c[4], a3 = S(20) * c[5];
  const S j0 = S(6) * c[3], j1 = S(24) * c[4], j2 = S(60) * c[5];
  auto vel = [&](S t) { return v0 + t * (v1 + t * (v2 + t * (v3 + t * v4))); };
  auto acc = [&](S t) { return a0 + t * (a1 + t * (a2 + t * a3)); };
  auto jerk = [&](S t) { return j0 + t * (j1 + t * j2); };

  // The breakpoints: 0, the jerk roots and the inflection point of qddot (the root of its second
  // derivative j1 + 2 j2 t) inside (0, T) in increasing order, T. Between two of them qddot is
  // monotone and of one convexity.
  S b[5];
  int nb = 0;
  auto add = [&](S t) {
    if (t > S(0) && t < T) b[nb++] = t;
  };
  b[nb++] = S(0);
  S r[3] = {T, T, T};  // outside (0, T) unless found
  if (j2 != S(0)) {
    const S disc = j1 * j1 - S(4) * j2 * j0;
    if (disc >= S(0)) {
      // The stable pair: q = -(j1 + sign(j1) sqrt(disc)) / 2, roots q / j2 and j0 / q.
      const S q = S(-0.5) * (j1 + std::copysign(std::sqrt(disc), j1));
      r[0] = q / j2;
      r[1] = q != S(0) ? j0 / q : r[0];
    }
    r[2] = -j1 / (S(2) * j2);
  } else if (j1 != S(0)) {
    r[0] = -j0 / j1;
  }
  // Three compare-exchanges (no library sort: its introsort recurses).
  if (r[0] > r[1]) std::swap(r[0], r[1]);
  if (r[1] > r[2]) std::swap(r[1], r[2]);
  if (r[0] > r[1]) std::swap(r[0], r[1]);
  for (int i = 0; i < 3; ++i)
    if (i == 0 || r[i] != r[i - 1]) add(r[i]);
  b[nb++] = T;

  QuinticPeaks<S> p;
  S ab[5];
  for (int i = 0; i < nb; ++i) {
    ab[i] = acc(b[i]);
    p.acceleration = std::max(p.acceleration, std::abs(ab[i]));
    p.velocity = std::max(p.velocity, std::abs(vel(b[i])));
  }
  for (int i = 0; i + 1 < nb; ++i) {
    const S l = b[i], h = b[i + 1], fl = ab[i], fh = ab[i + 1];
    if (!((fl < S(0) && fh > S(0)) || (fl > S(0) && fh < S(0)))) continue;
    // Newton from the end where qddot and its curvature have the same sign (Fourier's
    // condition): on a monotone piece of one convexity the iterates approach the root t* from
    // that side without passing it, and the chord from the newest iterate to the other end
    // passes it, so t* lies between the two.
    const S curvature = j1 + j2 * (l + h);  // the jerk's slope j1 + 2 j2 t at the middle
    const bool from_low = fl * curvature > S(0) || curvature == S(0);
    S x = from_low ? l : h, fx = from_low ? fl : fh;
    const S far = from_low ? h : l, ffar = from_low ? fh : fl;
    for (int k = 0; k < kPeakNewtonSteps && fx != S(0); ++k) {
      const S d = jerk(x);
      if (d == S(0)) break;
      const S next = std::clamp(x - fx / d, std::min(l, h), std::max(l, h));
      if (from_low ? !(next > x) : !(next < x)) break;  // no progress: converged to rounding
      x = next;
      fx = acc(x);
    }
    const S chord = fx != ffar ? x - fx * (far - x) / (ffar - fx) : x;
    p.velocity = std::max(p.velocity, std::abs(vel(x)) + std::abs(fx) * std::abs(chord - x));
  }
  return p;
}

}  // namespace hip::control
