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
#pragma once

#include "lvicalib/lie.h"

namespace lvicalib {

struct LidarImuPoseJacobians {
  Mat6 d_r_d_T_W_I1;
  Mat6 d_r_d_T_W_Ik;
  Mat6 d_r_d_T_I_L;
};

Vec6 LidarImuPoseResidual(const Pose& z_T_L1_Lk,
                          const Pose& T_W_I1,
                          const Pose& T_W_Ik,
                          const Pose& T_I_L,
                          LidarImuPoseJacobians* J = nullptr);

}  // namespace lvicalib
