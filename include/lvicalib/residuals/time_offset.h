// Clock offsets inside the residual families (DESIGN.md section 3, "Clock
// offsets"). Shared by the EKF updates and the Ceres factors.
//
// Convention: a sample stamped t_S by sensor S was taken at IMU time
//   t_I = t_S + dt_I_S                   (dt_I_C is Kalibr's timeshift_cam_imu).
// A state (EKF clone or batch node) holds T_W_I at t_n = t_S + dt0, with dt0
// the offset in use when that state was placed. At the offset dt_I_S the
// measurement was taken delta = dt_I_S - dt0 later than t_n, and the pose
// there is, to first order in delta (the angular rate omega_I, rad/s, in I,
// and the velocity v_W, m/s, in W, taken at t_n as constants):
//   T_W_I(t_n + delta) = ( R_W_I Exp(omega_I delta),  t_W_I + v_W delta ).
// The neglected terms are the angular and linear acceleration's
// 0.5 alpha delta^2: 2.5 um and 2.5 urad at 5 m/s^2, 5 rad/s^2 and 1 ms, and
// the offsets move by far less than 1 ms once initialised (calib/time_offset_init.h).
//
// Jacobians, tangent [rotation; translation] with right perturbations (lie.h):
//   d T(delta) / d T_W_I = blockdiag( Exp(omega_I delta)^T,  I )   (6x6)
//   d T(delta) / d delta = [ omega_I ;  v_W ]                        (6x1)
// (R Exp(e) Exp(w delta) = R Exp(w delta) Exp(Exp(w delta)^T e), and
// Exp(w (delta + eps)) = Exp(w delta) Exp(w eps) on one axis). A residual r(T)
// with tangent Jacobian J_r_T therefore gets
//   d r / d dt_I_S = J_r_T [ omega_I ; v_W ].
#pragma once

#include "lvicalib/lie.h"

namespace lvicalib {

/// The motion of the IMU at a state's time, what a clock offset acts through.
struct ImuRate {
  Vec3 omega_I = Vec3::Zero();  ///< angular rate in I (bias-corrected gyro), rad/s
  Vec3 v_W = Vec3::Zero();      ///< velocity of I in W, m/s
  Vec6 Tangent() const {
    Vec6 xi;
    xi << omega_I, v_W;
    return xi;
  }
};

/// T_W_I(t_n + delta_s) from the state T_W_I at t_n (first order, above).
/// Fills the Jacobians when non-null.
inline Pose ShiftPoseInTime(const Pose& T_W_I, const ImuRate& rate, double delta_s,
                            Mat6* d_T_d_T_W_I = nullptr, Vec6* d_T_d_delta = nullptr) {
  const Quat dq = ExpQuat<double>(Vec3(rate.omega_I * delta_s));
  if (d_T_d_T_W_I) {
    d_T_d_T_W_I->setIdentity();
    d_T_d_T_W_I->topLeftCorner<3, 3>() = dq.toRotationMatrix().transpose();
  }
  if (d_T_d_delta) *d_T_d_delta = rate.Tangent();
  return Pose((T_W_I.q * dq).normalized(), T_W_I.t + rate.v_W * delta_s);
}

/// A state placed with offset dt0_s, moving at `rate`: what a factor needs
/// to evaluate its measurement at the current offset dt_I_S.
struct ClockShift {
  ImuRate rate;
  double dt0_s = 0;  ///< the offset the state was placed with, s
  Pose At(const Pose& T_W_I, double dt_I_S_s, Mat6* d_T_d_T_W_I = nullptr, Vec6* d_T_d_dt = nullptr) const {
    return ShiftPoseInTime(T_W_I, rate, dt_I_S_s - dt0_s, d_T_d_T_W_I, d_T_d_dt);
  }
};

}  // namespace lvicalib
