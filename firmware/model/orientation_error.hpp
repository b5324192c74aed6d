// firmware/model/orientation_error.hpp: the angle between two platform orientations, the
// rotation angle of R(a)^T R(b) with R of paper eq. 4 (rotation.hpp): the tracking error the
// node reports and the simulator and tests measure.
//
// The axis-angle form atan2(sin, cos) with sin = |axial part of R(a)^T R(b)| / 2 and
// cos = (trace - 1) / 2, not acos(cos): near zero acos's slope is infinite, so one rounding of the
// trace moves the angle by about sqrt(2 eps), which in float puts a floor of about 3.5e-4 rad
// under every reported error however small the true one; the sine keeps full relative precision.
// On the MCU (float) the atan2 is atan2_fast (trig.hpp), cheaper than the library's acos it
// replaces; in double it is <cmath>'s, the bits the host's stored figures were measured with.
#pragma once

#include <cmath>
#include <type_traits>

#include "firmware/model/parameters.hpp"
#include "firmware/model/rotation.hpp"
#include "firmware/model/trig.hpp"

namespace hip::model {

template <typename S>
S orientation_error(const Vec3<S>& a, const std::type_identity_t<Vec3<S>>& b) noexcept {
  const Mat3<S> r = rotation(a).transpose() * rotation(b);
  const Vec3<S> axial(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
  const S sin_angle = S(0.5) * axial.norm();
  const S cos_angle = S(0.5) * (r.trace() - S(1));
  if constexpr (std::is_same_v<S, float>) {
    return atan2_fast(sin_angle, cos_angle);
  } else {
    return std::atan2(sin_angle, cos_angle);
  }
}

}  // namespace hip::model
