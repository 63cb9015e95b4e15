// The simulated rig's motion, analytic in time (exact derivatives):
//   p_W_I(t) = c + s(t) d(t),             d_i(t) = A_i sin(2 pi f_i tau + phi_i)
//   R_W_I(t) = R_W_R0 Exp(s(t) g(t)) R_R_I,  g_i(t) = B_i sin(2 pi h_i tau + psi_i)
// with tau = t - static_start and s(t) a quintic smoothstep from 0 (still
// start) to 1 over ramp_s, so position, velocity and acceleration are
// continuous. The angular velocity is omega_I = R_R_I^T Jr(theta) theta_dot
// with theta = s g (rotations about the rig axes); the acceleration is the
// analytic second derivative of p. R_W_R0 points the rig x axis at the board
// centre, z up (scenario.h).
#pragma once

#include "lvicalib/lie.h"
#include "lvicalib/sim/scenario.h"

namespace lvicalib::sim {

struct RigState {
  Pose T_W_I;
  Vec3 v_W = Vec3::Zero();      ///< m/s
  Vec3 a_W = Vec3::Zero();      ///< m/s^2, kinematic (without gravity)
  Vec3 omega_I = Vec3::Zero();  ///< rad/s, in I
};

class RigMotion {
 public:
  explicit RigMotion(const Scenario& scenario);
  /// The state at t seconds after the first IMU sample.
  RigState At(double t) const;
  const Pose& T_W_I0() const { return T_W_I0_; }

 private:
  MotionConfig m_;
  Quat q_W_R0_, q_R_I_;
  Pose T_W_I0_;
  Vec3 phase_p_, phase_r_;
};

}  // namespace lvicalib::sim
