// LiDAR-IMU residual family (DESIGN.md section 4.2; Mishra et al., MFI 2021):
// the pose of a motion-compensated scan k in the first scan's frame L1, from
// scan matching. Shared by the EKF update and the Ceres factor.
//
// Measurement: z = T_L1_Lk (SO(3) x R^3), with a 6x6 covariance.
// Prediction: h = T_I_L^-1 T_W_I1^-1 T_W_Ik T_I_L. With M = T_W_I1^-1 T_W_Ik
// (R_M = R_1^T R_k, t_M = R_1^T (t_k - t_1)) and X = T_I_L:
//   R_h = R_X^T R_M R_X,   t_h = R_X^T (R_M t_X + t_M - t_X).
// Residual r = h (-) z = [Log(R_z^T R_h); t_h - t_z]   (6).
// States (tangent [rotation; translation], right rotation perturbation,
// additive translation): T_W_I1, T_W_Ik, T_I_L. With
// w = R_k t_X + t_k - t_1 and Jr^-1 = RightJacobianInverseSO3(r_R):
//   d r_R / d theta_1 = -Jr^-1 R_h^T R_X^T      d r_t / d theta_1 = R_X^T [R_1^T w]x
//   d r_R / d t_1     = 0                       d r_t / d t_1     = -R_X^T R_1^T
//   d r_R / d theta_k =  Jr^-1 R_X^T            d r_t / d theta_k = -R_X^T R_1^T R_k [t_X]x
//   d r_R / d t_k     = 0                       d r_t / d t_k     =  R_X^T R_1^T
//   d r_R / d theta_X =  Jr^-1 (I - R_h^T)      d r_t / d theta_X = [t_h]x
//   d r_R / d t_X     = 0                       d r_t / d t_X     =  R_X^T (R_M - I)
// (each rotation perturbation moves R_h on the right by the matrix shown
// times the perturbation; Log(R_z^T R_h Exp(e)) ~ r_R + Jr^-1(r_R) e).
//
// Noise model: the scan pose's covariance Sigma_z (6x6) is taken as the
// covariance of the residual r itself, in both the EKF (R = Sigma_z) and the
// factor (whitened by Sigma_z^-1/2). Mapping it exactly would multiply the
// rotation rows by d r_R / d z = -Jr^-1(r_R), which depends on the state:
// the factor's whitening would then move with the solve, and its Jacobian
// would miss that dependence. The difference is of the order |r_R| / 2:
// while the filter converges r_R carries the initial rotation's error (the
// hand-eye's, a degree or two: 1-2 %), and at the solution only the match's
// noise (about 1e-3 rad: 0.05 %), in both cases below the uncertainty of
// Sigma_z itself (its scale is estimated from the data to a relative
// 1-sigma near 0.25).
//
// The drift as a state (the batch with BatchOptions::scan_pose_drift): the
// error of z_k is the sweep's own noise w_k plus the drift of the map it
// was matched against, d_k, common to the sweeps that follow (see
// RelativeScanPoseBetween below). In r's tangent, to first order,
//   r_k = h_k (-) z_k = d_k + w_k,   w_k ~ N(0, W_k),
//   d_k - d_a ~ N(0, Q_k) for consecutive matched sweeps a, k, d = 0 at the
//   first sweep (the map's origin, z_1 = I exactly),
// with W_k = D_w C_k D_w and Q_k = n_k D_q C_k D_q, C_k the matcher's
// covariance, D = diag(sqrt(s_rot) x3, sqrt(s_trans) x3) the fitted scales
// and n_k the sweeps' spacing in sweep periods. The factor's residual is
// W_k^-1/2 (r_k - d_k): its Jacobians are r's above and -W_k^-1/2 on d_k;
// the walk's is Q_k^-1/2 (d_k - d_a) (factors/scan_drift_walk_factor.h).
// The scales come from the residuals' increments (SplitScanNoise,
// src/calib/batch_problem.h): for white w and drift steps q,
// Var(r_k - r_a) = 2w + q and Cov of successive increments = -w.
#pragma once

#include "lvicalib/lie.h"

namespace lvicalib {

struct LidarImuPoseJacobians {
  Mat6 d_r_d_T_W_I1;
  Mat6 d_r_d_T_W_Ik;
  Mat6 d_r_d_T_I_L;
};

/// The prediction h = T_I_L^-1 T_W_I1^-1 T_W_Ik T_I_L: the pose of the
/// sweep at T_W_Ik in the LiDAR frame of the sweep at T_W_I1. The EKF's
/// prediction, the batch's and the initialisation's odometry priors use it.
inline Pose PredictedScanPose(const Pose& T_W_I1, const Pose& T_W_Ik, const Pose& T_I_L) {
  return T_I_L.Inverse() * T_W_I1.Inverse() * T_W_Ik * T_I_L;
}

Vec6 LidarImuPoseResidual(const Pose& z_T_L1_Lk,
                          const Pose& T_W_I1,
                          const Pose& T_W_Ik,
                          const Pose& T_I_L,
                          LidarImuPoseJacobians* J = nullptr);

/// A scan-to-map odometry's poses T_L1_Lk drift: each keyframe joins the map
/// at its own estimated pose, so the error of z_k is a random walk over the
/// recording, common to every later sweep, while the matcher's covariance
/// describes only the sweep's own noise against the map. Between two sweeps
/// matched against the same map the common error cancels, so the relative
/// pose of sweep k from sweep a,
///   z_a_k = z_a^-1 z_k:  R = R_a^T R_k,  t = R_a^T (t_k - t_a),
/// has the covariance of the two sweeps' own noises (independent), mapped
/// to z_a_k's tangent:
///   C_a_k = J_k C_k J_k^T + J_a C_a J_a^T,
///   J_k = [I 0; 0 R_a^T],   J_a = [-R^T 0; [t]x -R_a^T]
/// (perturbing R_a by Exp(e) turns R into R Exp(-R^T e) and t into t + [t]x e
/// to first order; t_a + d into t - R_a^T d). The same residual above then
/// applies with T_W_I1 the IMU pose at sweep a (the "L1" of z_a_k is L_a).
/// The batch's factors use it with BatchOptions::scan_pose_reference =
/// kPreviousScan (the EKF carries the drift as a state instead,
/// ekf/extrinsic_ekf.h); tests/residuals/residuals_test.cc checks J_a and
/// J_k numerically.
struct RelativeScanPose {
  Pose z_T_La_Lk;
  Mat6 covariance;
};
RelativeScanPose RelativeScanPoseBetween(const Pose& z_T_L1_La, const Mat6& C_a, const Pose& z_T_L1_Lk,
                                         const Mat6& C_k, Mat6* J_a = nullptr, Mat6* J_k = nullptr);

}  // namespace lvicalib
