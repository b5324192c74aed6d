// firmware/model/mass_properties.hpp: mass, centre of mass and inertia of simple solids and of
// their unions, and the parallel-axis shift to the mechanism's centre O. The default parameters
// derive every body from its shape with these; the dynamics uses inertia_about_origin.
// Written by hand: three textbook formulas (box inertia, Steiner, composition).
#pragma once

#include "firmware/model/parameters.hpp"

namespace hip::model {

// Parallel-axis term m (|d|^2 1 - d d^T) for a point mass offset d.
template <typename S>
Mat3<S> steiner(S mass, const Vec3<S>& d) {
  return mass * (d.squaredNorm() * Mat3<S>::Identity() - d * d.transpose());
}

// A solid rectangular box of the given density, edges along the body axes, centred at `centre`,
// edge lengths `size`: I_xx = m (b^2 + c^2) / 12 and cyclic.
template <typename S>
RigidBody<S> solid_box(S density, const Vec3<S>& centre, const Vec3<S>& size) {
  RigidBody<S> b;
  b.mass = density * size(0) * size(1) * size(2);
  b.com = centre;
  const Vec3<S> sq = size.cwiseProduct(size);
  b.inertia = Mat3<S>::Zero();
  b.inertia(0, 0) = b.mass * (sq(1) + sq(2)) / S(12);
  b.inertia(1, 1) = b.mass * (sq(0) + sq(2)) / S(12);
  b.inertia(2, 2) = b.mass * (sq(0) + sq(1)) / S(12);
  return b;
}

// A solid cylinder of mass m, radius r, length l, axis along the body axis `axis` (0, 1, 2),
// centred at `centre`: I_axis = m r^2 / 2, I_perp = m (3 r^2 + l^2) / 12.
template <typename S>
RigidBody<S> solid_cylinder(S mass, S radius, S length, int axis, const Vec3<S>& centre) {
  RigidBody<S> b;
  b.mass = mass;
  b.com = centre;
  const S perp = mass * (S(3) * radius * radius + length * length) / S(12);
  b.inertia = Mat3<S>::Identity() * perp;
  b.inertia(axis, axis) = mass * radius * radius / S(2);
  return b;
}

// The union of two bodies given in the same frame.
template <typename S>
RigidBody<S> combine(const RigidBody<S>& a, const RigidBody<S>& b) {
  RigidBody<S> c;
  c.mass = a.mass + b.mass;
  if (c.mass <= S(0)) return c;
  c.com = (a.mass * a.com + b.mass * b.com) / c.mass;
  c.inertia = a.inertia + steiner(a.mass, Vec3<S>(a.com - c.com)) + b.inertia +
              steiner(b.mass, Vec3<S>(b.com - c.com));
  return c;
}

// Inertia about the frame origin (the centre O for every body of the mechanism), body frame.
// The same body uniformly k times denser: mass and inertia times k, the centre of mass where it
// was. How the simulator's runs and the tests perturb a plant against the model.
template <typename S>
void scale_mass(RigidBody<S>& b, S k) noexcept {
  b.mass *= k;
  b.inertia *= k;
}

template <typename S>
Mat3<S> inertia_about_origin(const RigidBody<S>& b) {
  return b.inertia + steiner(b.mass, b.com);
}

}  // namespace hip::model
