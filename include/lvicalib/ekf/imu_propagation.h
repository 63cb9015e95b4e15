// IMU propagation of the error-state EKF (DESIGN.md section 5): the mean by
// strapdown integration (imu_integration.h), the covariance of the 15 IMU
// error states by the discrete transition and noise of one step.
//
// Error state (right perturbation, lie.h):
//   R_W_I = R_hat Exp(dtheta), p = p_hat + dp, v = v_hat + dv,
//   b_g = b_g_hat + db_g, b_a = b_a_hat + db_a;  order [dtheta, dp, dv, db_g, db_a].
// Continuous error dynamics with w = w_m - b_g, f = a_m - b_a:
//   dtheta' = -[w]x dtheta - db_g - n_g
//   dp'     = dv
//   dv'     = -R [f]x dtheta - R db_a - R n_a
//   db_g'   = n_bg,  db_a' = n_ba
// One step of dt (w, f the means over the step, R at its start):
//   Phi_tt = Exp(w dt)^T        Phi_tbg = -Jr(w dt) dt
//   Phi_pt = -R [f]x dt^2 / 2   Phi_pv = I dt   Phi_pba = -R dt^2 / 2
//   Phi_vt = -R [f]x dt         Phi_vba = -R dt
// Noise (Kalibr continuous densities, DESIGN.md section 2): white noise of
// density s adds s^2 dt to its state's variance per step; Q is block
// diagonal in dtheta (gyro density), dv (accelerometer density, rotated by R:
// isotropic so R Q R^T = Q), db_g and db_a (random walks).
#pragma once

#include <Eigen/Core>

#include "lvicalib/imu_integration.h"

namespace lvicalib {

using Mat15 = Eigen::Matrix<double, 15, 15>;

struct ImuNoise {
  double gyroscope_noise_density = 0;      ///< rad/s/sqrt(Hz)
  double gyroscope_random_walk = 0;        ///< rad/s^2/sqrt(Hz)
  double accelerometer_noise_density = 0;  ///< m/s^2/sqrt(Hz)
  double accelerometer_random_walk = 0;    ///< m/s^3/sqrt(Hz)
};

struct ImuState {
  NavState nav;
  Vec3 b_g = Vec3::Zero();
  Vec3 b_a = Vec3::Zero();
};

/// Propagates the mean from sample a to sample b and returns the step's
/// transition Phi and noise Q (P+ = Phi P Phi^T + Q for the IMU block; the
/// EKF applies Phi to the cross-covariances with the other states too).
void PropagateImu(const ImuSample& a, const ImuSample& b, const Vec3& g_W, const ImuNoise& noise,
                  ImuState* state, Mat15* Phi, Mat15* Q);

}  // namespace lvicalib
