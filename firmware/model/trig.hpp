// firmware/model/trig.hpp: sine/cosine and atan2 for the model's per-cycle path (euler_trig: sin
// and cos of alpha, beta, gamma; home_branch_theta: atan2 for theta_1, theta_2), in float and
// double, to about 1 ulp (tests/model/test_trig.cpp checks them against <cmath>).
// Why by hand: they were a quarter of the fused inverse dynamics' instructions (glibc's sincos
// ~120 and atan2 ~150 instructions a call: argument checks, exact reduction for any |x|, slow
// paths for the last half ulp), and the firmware may use Eigen only, whose 3.4 has no double
// sin/cos/atan. The cycle's angles are a few radians, so a short Cody-Waite reduction suffices;
// anything outside that range, non-finite or 0/0 goes to <cmath> unchanged.
// The polynomials are the published ones: double from fdlibm (k_sin.c, k_cos.c, s_atan.c;
// "Copyright (C) 1993 by Sun Microsystems, Inc. Developed at SunSoft, a Sun Microsystems, Inc.
// business. Permission to use, copy, modify, and distribute this software is freely granted,
// provided that this notice is preserved."), float sin/cos from Cephes (sinf.c) and float atan
// from fdlibm's s_atanf.c (same notice).
#pragma once

#include <cmath>
#include <type_traits>

namespace hip::model {

template <typename S>
struct SinCos {
  S s, c;
};

namespace trig_detail {

// sin and cos on [-pi/4, pi/4].
inline SinCos<double> kernel(double x) {
  const double z = x * x;
  const double rs = 8.33333333332248946124e-03 +
                    z * (-1.98412698298579493134e-04 +
                         z * (2.75573137070700676789e-06 +
                              z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)));
  const double sn = x + z * x * (-1.66666666666666324348e-01 + z * rs);
  const double rc =
      z * (4.16666666666666019037e-02 +
           z * (-1.38888888888741095749e-03 +
                z * (2.48015872894767294178e-05 +
                     z * (-2.75573143513906633035e-07 +
                          z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
  // fdlibm's k_cos: 1 - z/2 split so that the rounding of 1 - z/2 is recovered.
  const double hz = 0.5 * z, w = 1.0 - hz;
  const double cs = w + (((1.0 - w) - hz) + z * rc);
  return {sn, cs};
}

inline SinCos<float> kernel(float x) {
  const float z = x * x;
  const float sn = ((-1.9515295891e-4f * z + 8.3321608736e-3f) * z - 1.6666654611e-1f) * z * x + x;
  const float cs =
      ((2.443315711809948e-5f * z - 1.388731625493765e-3f) * z + 4.166664568298827e-2f) * z * z -
      0.5f * z + 1.0f;
  return {sn, cs};
}

// pi/2 in pieces whose products with a small integer are exact (Cody-Waite), the largest |x|
// they serve, and 2/pi.
template <typename S>
struct Reduction;
template <>
struct Reduction<double> {
  static constexpr double two_over_pi = 6.36619772367581382433e-01;
  static constexpr double pio2_1 = 1.57079632673412561417e+00;   // first 33 bits of pi/2
  static constexpr double pio2_1t = 6.07710050650619224932e-11;  // pi/2 - pio2_1
  static constexpr double limit = 1.0e5;
};
template <>
struct Reduction<float> {
  static constexpr float two_over_pi = 0.636619772367581f;
  static constexpr float pio2_1 = 1.5703125f;  // Cephes DP1..DP3, doubled
  static constexpr float pio2_2 = 4.837512969970703125e-4f;
  static constexpr float pio2_3 = 7.54978995489188216e-8f;
  static constexpr float limit = 8192.0f;
};

inline double atan_kernel(double x);  // x >= 0
inline float atan_kernel(float x);

}  // namespace trig_detail

// sin(x) and cos(x) together.
template <typename S>
SinCos<S> sin_cos(S x) {
  using std::abs;
  using R = trig_detail::Reduction<S>;
  // The kernel's own range, kept clear of pi/4 so that the rounding of x 2/pi + 1/2 below could
  // not give n = 1 either: there the reduction is the identity (n = 0, y = x exactly), so this
  // returns the same bits without it. The cycle's angles are mostly here.
  if (abs(x) < S(0.78)) return trig_detail::kernel(x);
  if (!(abs(x) <= R::limit)) return {std::sin(x), std::cos(x)};  // also NaN and +-inf
  const int n = static_cast<int>(x * R::two_over_pi + (x >= S(0) ? S(0.5) : S(-0.5)));
  const S fn = static_cast<S>(n);
  S y;
  if constexpr (std::is_same_v<S, double>) {
    y = (x - fn * R::pio2_1) - fn * R::pio2_1t;
  } else {
    y = ((x - fn * R::pio2_1) - fn * R::pio2_2) - fn * R::pio2_3;
  }
  const SinCos<S> k = trig_detail::kernel(y);
  switch (n & 3) {
    case 0:
      return {k.s, k.c};
    case 1:
      return {k.c, -k.s};
    case 2:
      return {-k.s, -k.c};
    default:
      return {-k.c, k.s};
  }
}

// atan2(y, x) in (-pi, pi], as std::atan2.
template <typename S>
S atan2_fast(S y, S x) {
  using std::abs;
  using std::copysign;
  const S ax = abs(x), ay = abs(y);
  // 0/0, infinities and NaN: <cmath>'s conventions.
  if (!(ax > S(0)) || !(ax - ax == S(0)) || !(ay - ay == S(0))) return std::atan2(y, x);
  const S z = trig_detail::atan_kernel(ay / ax);  // atan(|y/x|) in [0, pi/2]
  if (x > S(0)) return copysign(z, y);
  if constexpr (std::is_same_v<S, double>) {
    return copysign(3.14159265358979311600e+00 - (z - 1.22464679914735317720e-16), y);
  } else {
    return copysign(3.1415925026e+00f - (z - 1.5099578832e-07f), y);
  }
}

namespace trig_detail {

// fdlibm's atan for x >= 0: reduce to |t| < 7/16 about atan(0.5), atan(1), atan(1.5), atan(inf).
inline double atan_kernel(double x) {
  static constexpr double atanhi[] = {4.63647609000806093515e-01, 7.85398163397448278999e-01,
                                      9.82793723247329054082e-01, 1.57079632679489655800e+00};
  static constexpr double atanlo[] = {2.26987774529616870924e-17, 3.06161699786838301793e-17,
                                      1.39033110312309984516e-17, 6.12323399573676603587e-17};
  int id;
  if (x < 0.4375) {
    id = -1;
  } else if (x < 0.6875) {
    id = 0;
    x = (2.0 * x - 1.0) / (2.0 + x);
  } else if (x < 1.1875) {
    id = 1;
    x = (x - 1.0) / (x + 1.0);
  } else if (x < 2.4375) {
    id = 2;
    x = (x - 1.5) / (1.0 + 1.5 * x);
  } else {
    id = 3;
    x = -1.0 / x;
  }
  const double z = x * x, w = z * z;
  const double s1 =
      z * (3.33333333333329318027e-01 +
           w * (1.42857142725034663711e-01 +
                w * (9.09088713343650656196e-02 +
                     w * (6.66107313738753120669e-02 +
                          w * (4.97687799461593236017e-02 + w * 1.62858201153657823623e-02)))));
  const double s2 =
      w * (-1.99999999998764832476e-01 +
           w * (-1.11111104054623557880e-01 +
                w * (-7.69187620504482999495e-02 +
                     w * (-5.83357013379057348645e-02 + w * -3.65315727442169155270e-02))));
  if (id < 0) return x - x * (s1 + s2);
  return atanhi[id] - ((x * (s1 + s2) - atanlo[id]) - x);
}

inline float atan_kernel(float x) {
  static constexpr float atanhi[] = {4.6364760399e-01f, 7.8539812565e-01f, 9.8279368877e-01f,
                                     1.5707962513e+00f};
  static constexpr float atanlo[] = {5.0121582440e-09f, 3.7748947079e-08f, 3.4473217170e-08f,
                                     7.5497894159e-08f};
  int id;
  if (x < 0.4375f) {
    id = -1;
  } else if (x < 0.6875f) {
    id = 0;
    x = (2.0f * x - 1.0f) / (2.0f + x);
  } else if (x < 1.1875f) {
    id = 1;
    x = (x - 1.0f) / (x + 1.0f);
  } else if (x < 2.4375f) {
    id = 2;
    x = (x - 1.5f) / (1.0f + 1.5f * x);
  } else {
    id = 3;
    x = -1.0f / x;
  }
  const float z = x * x, w = z * z;
  const float s1 = z * (3.3333328366e-01f + w * (1.4253635705e-01f + w * 6.1687607318e-02f));
  const float s2 = w * (-1.9999158382e-01f + w * -1.0648017377e-01f);
  if (id < 0) return x - x * (s1 + s2);
  return atanhi[id] - ((x * (s1 + s2) - atanlo[id]) - x);
}

}  // namespace trig_detail
}  // namespace hip::model
