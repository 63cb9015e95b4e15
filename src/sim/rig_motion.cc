#include "lvicalib/sim/rig_motion.h"

#include <cmath>

#include "lvicalib/units.h"

namespace lvicalib::sim {

RigMotion::RigMotion(const Scenario& s) : m_(s.motion) {
  // Rest orientation of the rig: x horizontal towards the board, z up.
  Vec3 x = s.board.center_W - m_.center_W;
  x.z() = 0.0;
  x.normalize();
  const Vec3 z = Vec3::UnitZ();
  const Vec3 y = z.cross(x);
  Mat3 R_W_R;
  R_W_R.col(0) = x;
  R_W_R.col(1) = y;
  R_W_R.col(2) = z;
  q_W_R0_ = Quat(R_W_R);
  q_R_I_ = s.T_R_I.q;
  T_W_I0_ = Pose(q_W_R0_ * q_R_I_, m_.center_W);
  // Fixed, distinct phases so the axes are not in lockstep.
  phase_p_ = Vec3(0.0, 1.3, 2.1);
  phase_r_ = Vec3(0.7, 2.9, 4.4);
}

RigState RigMotion::At(double t) const {
  // Smoothstep s(t) and its derivatives.
  const double u = std::clamp((t - m_.static_start_s) / m_.ramp_s, 0.0, 1.0);
  const double s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
  const double ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) / m_.ramp_s;
  const double dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (m_.ramp_s * m_.ramp_s);
  const double tau = t - m_.static_start_s;

  Vec3 d, dd, ddd, g, dg;
  const Vec3 rot_amp = m_.rotation_amplitude_deg * kRadPerDeg;
  for (int i = 0; i < 3; ++i) {
    const double wp = 2.0 * M_PI * m_.translation_frequency_hz(i);
    const double ap = m_.translation_amplitude_m(i);
    d(i) = ap * std::sin(wp * tau + phase_p_(i));
    dd(i) = ap * wp * std::cos(wp * tau + phase_p_(i));
    ddd(i) = -ap * wp * wp * std::sin(wp * tau + phase_p_(i));
    const double wr = 2.0 * M_PI * m_.rotation_frequency_hz(i);
    g(i) = rot_amp(i) * std::sin(wr * tau + phase_r_(i));
    dg(i) = rot_amp(i) * wr * std::cos(wr * tau + phase_r_(i));
  }
  RigState out;
  const Vec3 theta = s * g;
  const Vec3 dtheta = ds * g + s * dg;
  out.T_W_I = Pose(q_W_R0_ * ExpQuat<double>(theta) * q_R_I_, m_.center_W + s * d);
  out.v_W = ds * d + s * dd;
  out.a_W = dds * d + 2.0 * ds * dd + s * ddd;
  // R_W_I = R_W_R0 Exp(theta) R_R_I: the rig rate Jr(theta) theta_dot seen in I.
  out.omega_I = q_R_I_.conjugate() * (RightJacobianSO3(theta) * dtheta);
  return out;
}

}  // namespace lvicalib::sim
