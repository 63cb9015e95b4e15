// The daisy-chained camera-LiDAR extrinsic T_C_L = T_I_C^-1 T_I_L and its
// covariance to first order, in the project's SO(3) x R^3 tangent (lie.h:
// right rotation perturbation, additive translation).
//
// With T_I_C <- (R_I_C Exp(a), t_I_C + b) and T_I_L <- (R_I_L Exp(c), t_I_L + e):
//   R_C_L' = Exp(-a) R_C_L Exp(c) = R_C_L Exp(c - R_C_L^T a)
//   t_C_L' = Exp(-a) R_I_C^T (t_I_L - t_I_C + e - b)
//          = t_C_L + [t_C_L]x a + R_I_C^T (e - b)
// so J = d[dtheta_C_L; dt_C_L] / d[a, b, c, e] =
//   [ -R_C_L^T     0        I    0      ]
//   [ [t_C_L]x  -R_I_C^T    0   R_I_C^T ]
// and Cov_C_L = J Cov_(I_C, I_L) J^T.
#pragma once

#include "lvicalib/lie.h"

namespace lvicalib {

using Mat12 = Eigen::Matrix<double, 12, 12>;

struct ChainedExtrinsic {
  Pose T_C_L;
  Mat6 covariance = Mat6::Zero();
  Eigen::Matrix<double, 6, 12> jacobian = Eigen::Matrix<double, 6, 12>::Zero();
};

/// `covariance` is the joint 12x12 of [dT_I_C; dT_I_L].
inline ChainedExtrinsic ChainCameraLidar(const Pose& T_I_C, const Pose& T_I_L, const Mat12& covariance) {
  ChainedExtrinsic out;
  out.T_C_L = T_I_C.Inverse() * T_I_L;
  const Mat3 R_C_L = out.T_C_L.R();
  const Mat3 R_I_C = T_I_C.R();
  auto& J = out.jacobian;
  J.block<3, 3>(0, 0) = -R_C_L.transpose();
  J.block<3, 3>(0, 6) = Mat3::Identity();
  J.block<3, 3>(3, 0) = Skew(out.T_C_L.t);
  J.block<3, 3>(3, 3) = -R_I_C.transpose();
  J.block<3, 3>(3, 9) = R_I_C.transpose();
  out.covariance = J * covariance * J.transpose();
  return out;
}

}  // namespace lvicalib
