// firmware/model/default_parameters.hpp: the compiled-in parameters of the paper's mechanism
// (section 5 and Table 1) and of the sized leg-payload variant. Every mass property is derived
// here from the link's shape, so the derivation is the code; config/default.toml holds the same
// numbers for the host (a test checks they are identical).
//
// Lengths. Table 1 lists l_i2 = l_i4 = 120 mm, l_i1 = 70 mm, l_i3 = 180 mm; section 5, whose
// calculation gives the 30.15 N mm peak torque we compare with, uses l_i2 = l_i4 = 110 mm,
// l_i1 = 50 mm, l_i3 = 180 mm. We use section 5's values so the comparison is like for like.
// The paper does not draw the lengths; our reading (the one consistent with l_i2 = l_i4) is
// that they are the radii, from O, of the joints of chain i:
//   l_i1 = r_N: the motor-side bearing of the proximal link sits at r_N N_i,
//   l_i2 = l_i4 = r_P: the intermediate hinge at r_P P_i, reached by both the proximal link (l_i2)
//        and the distal link (l_i4), hence the equality,
//   l_i3 = r_S: the platform hinge at r_S S_i.
// Each link is an L-shaped aluminium bar of cross-section B x T = 12 mm x 10 mm (B in the plane
// of the link's two axes, T normal to it), density 2700 kg/m^3 (the paper's "actual material"
// is not named; aluminium is what such prototypes are milled from):
//   proximal i, frame [N_i, P_i, N_i x P_i] with eq. 2's N_i (body_frames.hpp; the centre of
//     mass lies in the link's plane, so the sense of N_3 does not change its torques): an arm
//     parallel to P_i at x = r_N from the motor hub to the corner (y from 0 to r_P + B/2, so it
//     fills the corner), and an arm parallel to N_i at y = r_P from the corner to the P hinge
//     (x from 0 to r_N - B/2). Centre lines meet at the corner; no volume counted twice. Mass
//     rho B T (r_N + r_P) = 0.051840 kg, centre of mass (42.3, 72.3, 0) mm, inertia about it
//     [[70.69, 15.05, 0], [15.05, 11.29, 0], [0, 0, 81.12]] x 1e-6 kg m^2 (each arm
//     m (b^2 + c^2) / 12 about its own centre, moved to the link's centre of mass by the
//     parallel-axis theorem).
//   distal i, frame [P_i, S_i, P_i x S_i]: the same L spanning r_P (along P) and r_S (along S),
//     mass rho B T (r_P + r_S) = 0.093960 kg, centre of mass (89.2, 124.2, 0) mm, inertia
//     [[338.51, 109.05, 0], [109.05, 104.58, 0], [0, 0, 441.52]] x 1e-6 kg m^2.
//   platform, frame R(q): the paper puts its centroid at O (eq. 18) and gives no dimensions; we
//     take three orthogonal B x T bars through O along s_1, s_2, s_3, each 2 r_S long (hinge
//     bosses at +-r_S), which keeps the centroid at O. The central crossing (< 1.2 % of the
//     volume) is counted three times. Mass 3 rho B T 2 r_S = 0.34992 kg; inertia isotropic,
//     2.5242e-3 kg m^2 (per axis: two bars m (L^2 + w^2) / 12 plus one m (B^2 + T^2) / 12).
// Motor: maxon RE 40, 24 V winding (Table 1's "218012" is not a confirmed order number; the RE 40
// is the 150 W, 40 mm motor consistent with its 24 V supply): R = 0.299 Ohm, L = 0.08 mH,
// k_t = 30.2 mN m/A, nominal 181 mN m at 6 A, stall 2420 mN m, no-load 7580 rpm at 137 mA,
// winding thermal time constant 42.8 s. Rotor 142 g cm^2; Table 1's coupling (223085) is not
// specified either: modelled as an aluminium cylinder 25 mm x 30 mm, 1/2 rho pi r^4 l =
// 31.06 g cm^2. Direct drive 1:1, eta = 1 (coupling plus parallelogram four-bar, as the paper).
// Friction: the no-load current times k_t, 0.137 A x 30.2 mN m/A = 4.14 mN m, is the motor's
// friction at 7580 rpm; taken as Coulomb (brushes and ball bearings dominate), viscous 0.
// Encoder MR type L 1024 CPT: 4096 counts/turn. Supply 24 V. Current limit: 15 A, the EPOS4
// output current limit default (3001:02) and its peak rating; continuous duty is bounded by the
// motor's 6 A nominal current (thermal model elsewhere). Gravity 9.81 m/s^2 along -z of the base.
// Along eq. 36 these bodies need at most 24.6 N mm without gravity, the order of the paper's
// 30.15 N mm, but 283.7 N mm with it (the links' centres of mass sit 50-150 mm from O): peak
// motor torque 287 mN m exceeds the RE 40's nominal 181 mN m, within the 453 mN m the current
// limit allows; RMS 155 mN m (tests/model/test_sizing.cpp).
#pragma once

#include <cstddef>
#include <numbers>

#include "firmware/model/mass_properties.hpp"
#include "firmware/model/parameters.hpp"

namespace hip::model {

// An L of two B x T bars in the body's x-y plane: one parallel to y at x = a (y from 0 to b + B/2),
// one parallel to x at y = b (x from 0 to a - B/2). a, b are the joint radii (see above).
template <typename S>
RigidBody<S> l_bar(S a, S b, S width, S thickness, S density) {
  const S arm_y = b + width / S(2);
  const S arm_x = a - width / S(2);
  const RigidBody<S> along_y =
      solid_box(density, Vec3<S>(a, arm_y / S(2), S(0)), Vec3<S>(width, arm_y, thickness));
  const RigidBody<S> along_x =
      solid_box(density, Vec3<S>(arm_x / S(2), b, S(0)), Vec3<S>(arm_x, width, thickness));
  return combine(along_y, along_x);
}

// Three orthogonal bars of length 2 r through the origin (the platform model above).
template <typename S>
RigidBody<S> cross_of_bars(S r, S width, S thickness, S density) {
  const Vec3<S> o = Vec3<S>::Zero();
  const RigidBody<S> x = solid_box(density, o, Vec3<S>(S(2) * r, width, thickness));
  const RigidBody<S> y = solid_box(density, o, Vec3<S>(thickness, S(2) * r, width));
  const RigidBody<S> z = solid_box(density, o, Vec3<S>(width, thickness, S(2) * r));
  return combine(combine(x, y), z);
}

template <typename S>
Parameters<S> default_parameters() {
  Parameters<S> p;
  Geometry<S>& g = p.geometry;
  g.l1 = S(0.050);
  g.l2 = S(0.110);
  g.l3 = S(0.180);
  g.l4 = S(0.110);
  g.width = S(0.012);
  g.thickness = S(0.010);
  g.density = S(2700);
  for (std::size_t i = 0; i < 3; ++i) {
    p.proximal[i] = l_bar(g.l1, g.l2, g.width, g.thickness, g.density);
    p.distal[i] = l_bar(g.l4, g.l3, g.width, g.thickness, g.density);
  }
  p.platform = cross_of_bars(g.l3, g.width, g.thickness, g.density);
  p.payload = RigidBody<S>{};  // none

  const S pi = std::numbers::pi_v<S>;
  const S coupling_radius = S(0.0125), coupling_length = S(0.030);
  const S coupling_inertia = g.density * pi * coupling_radius * coupling_radius * coupling_radius *
                             coupling_radius * coupling_length / S(2);
  Motor<S>& m = p.motor;
  m.resistance = S(0.299);
  m.inductance = S(0.08e-3);
  m.torque_constant = S(30.2e-3);
  m.nominal_current = S(6.0);
  m.nominal_torque = S(0.181);
  m.stall_torque = S(2.42);
  m.no_load_speed = S(7580) * S(2) * pi / S(60);
  m.no_load_current = S(0.137);
  m.nominal_voltage = S(24);
  m.thermal_time_constant_winding = S(42.8);
  for (Drive<S>& d : p.drive) {
    d.rotor_inertia = S(142e-7) + coupling_inertia;
    d.gear_ratio = S(1);
    d.gear_efficiency = S(1);
    d.viscous = S(0);
    d.coulomb = m.no_load_current * m.torque_constant;
  }
  p.encoder.counts_per_turn = 4096;
  p.supply_voltage = S(24);
  p.current_limit = S(15);
  p.gravity = Vec3<S>(S(0), S(0), S(-9.81));
  return p;
}

// One maxon GP 42 C planetary gearhead option: reduction, max efficiency, inertia at the input.
// Efficiencies per stage count from maxon's catalogue (1 stage 90 %, 2 stages 81 %, 3 stages
// 72 %); the input inertia (~9.1 g cm^2, 14 g cm^2 for 3.5:1) is catalogue-typical, unverified.
struct GearheadOption {
  double ratio;
  double efficiency;
  double inertia;  // kg m^2 at the motor side
};
inline constexpr GearheadOption kGp42cOptions[] = {
    {3.5, 0.90, 14.0e-7}, {4.3, 0.90, 9.1e-7},   {12.0, 0.81, 9.1e-7}, {15.0, 0.81, 9.1e-7},
    {19.0, 0.81, 9.1e-7}, {26.0, 0.81, 9.1e-7},  {43.0, 0.81, 9.1e-7}, {53.0, 0.72, 9.1e-7},
    {74.0, 0.72, 9.1e-7}, {113.0, 0.72, 9.1e-7}, {156.0, 0.72, 9.1e-7}};
inline constexpr std::size_t kLegGearOption = 2;  // 12:1, two stages (sizing below)

// The paper's mechanism carrying a leg, with the gearhead the sizing calls for.
// Leg: 2 kg, centre of mass 0.1 m below O at home (platform frame (0, 0, -0.1): gravity is -z
// and the leg hangs along -z, see workspace.hpp), modelled as a solid cylinder 0.2 m long, radius
// 0.04 m along the platform z axis: I_zz = m r^2 / 2 = 1.6e-3 kg m^2,
// I_xx = I_yy = m (3 r^2 + l^2) / 12 = 7.467e-3 kg m^2 about its centre of mass.
// Sizing (tests/model/test_sizing.cpp recomputes it): along eq. 36 with this leg the peak link
// torque is 0.855 N m (chain 2, mostly the leg's gravity), against the RE 40's nominal 0.181 N m
// and the 0.453 N m the 15 A current limit allows. Rule: the peak motor torque over the whole
// cycle (gear loss, rotor and gear inertia, friction included) must not exceed the motor's
// nominal torque, so the cycle can run continuously and the current limit (2.5 x nominal) is
// left as headroom for the feedback. Direct drive fails (0.86 N m > 0.181), GP 42 C 4.3:1
// (eta 0.9) fails (0.225 N m); 12:1 with two stages (eta 0.81) is the smallest catalogue ratio
// that passes (0.092 N m, 51 % of nominal), at 16 rad/s motor speed peak, far below 7580 rpm.
template <typename S>
Parameters<S> leg_payload_parameters() {
  Parameters<S> p = default_parameters<S>();
  p.payload = solid_cylinder(S(2.0), S(0.04), S(0.2), 2, Vec3<S>(S(0), S(0), S(-0.1)));
  const GearheadOption& gear = kGp42cOptions[kLegGearOption];
  for (Drive<S>& d : p.drive) {
    d.gear_ratio = S(gear.ratio);
    d.gear_efficiency = S(gear.efficiency);
    d.rotor_inertia += S(gear.inertia);
  }
  return p;
}

}  // namespace hip::model
