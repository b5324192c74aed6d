// tests/model/mcu_probe.cpp: checked by the compiler (not run) for a Cortex-M4F by the ctest
// model.compiles_for_cortex_m4f: the firmware-side model instantiated in float, without
// exceptions or RTTI, with -Wdouble-promotion -Werror so no double arithmetic slips in.
#include "firmware/model/default_parameters.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/workspace.hpp"

using namespace hip::model;

extern "C" float hip_model_probe(const float* in, float* out) {
  const Parameters<float> p = default_parameters<float>();
  const Vec3<float> q(in[0], in[1], in[2]), qd(in[3], in[4], in[5]), qdd(in[6], in[7], in[8]);
  const InverseDynamics<float> id = inverse_dynamics(p, q, qd, qdd);
  const FkResult<float> fk = forward_kinematics(id.theta, q);
  const Vec3<float> a = forward_dynamics(p, id.theta, q, id.thetadot, id.tau_link);
  const QSpaceDynamics<float> qs = qspace_dynamics(p, id.theta, q, qd);
  const Vec3<float> qa = q_accel(id.theta, q, id.thetadot, id.thetaddot);
  for (int i = 0; i < 3; ++i) out[i] = id.tau_motor(i) + fk.q(i) + a(i) + qs.G(i) + qa(i);
  const DynamicsModel<float> dm = make_dynamics_model(p);
  out[0] += motor_torques(dm, id.theta, q, id.thetadot, id.thetaddot)(0) +
            inverse_dynamics(dm, q, qd, qdd).tau_link(1);
  return singularity_margin(q) + (within_limits(q) ? 1.0f : 0.0f) +
         kinetic_energy(p, id.theta, q, id.thetadot);
}
