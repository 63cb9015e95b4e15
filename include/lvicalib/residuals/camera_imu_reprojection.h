// Camera-IMU residual family (DESIGN.md section 4.1; Mirzaei & Roumeliotis
// 2008): one board corner in one image. Shared by the EKF update and the
// Ceres factor (factors/camera_imu_reprojection_factor.h).
//
// Measurement: z (2, px), the detected corner whose position X_W in W = B
// (the board frame) is known.
// Prediction, with p_I = R_W_I^T (X_W - t_W_I) and p_C = R_I_C^T (p_I - t_I_C):
//   h = pi(p_C)                         (pi: the camchain lens model)
// Residual (prediction minus measurement, px):
//   r = h - z                           (2)
// States, tangent [rotation; translation] with right rotation perturbations
// and additive translations (lie.h): T_W_I at the image time, T_I_C.
// Jacobians (J_pi = d pi / d p_C, 2x3):
//   d r / d T_W_I = J_pi R_I_C^T [ [p_I]x ,  -R_W_I^T ]          (2x6)
//   d r / d T_I_C = J_pi         [ [p_C]x ,  -R_I_C^T ]          (2x6)
// since R Exp(d) -> p_I = Exp(-d) R^T (.) ~ p_I + [p_I]x d, and the same for C.
// Noise: isotropic pixel noise, sigma in px (the detector's corner error).
#pragma once

#include <Eigen/Core>

#include "lvicalib/camera_model.h"
#include "lvicalib/lie.h"

namespace lvicalib {

struct ReprojectionJacobians {
  Eigen::Matrix<double, 2, 6> d_r_d_T_W_I;
  Eigen::Matrix<double, 2, 6> d_r_d_T_I_C;
};

/// Returns false (r untouched) when the corner is behind the camera.
bool CameraImuReprojectionResidual(const CameraModel& camera,
                                   const Vec3& X_W,
                                   const Eigen::Vector2d& z_px,
                                   const Pose& T_W_I,
                                   const Pose& T_I_C,
                                   Eigen::Vector2d* r,
                                   ReprojectionJacobians* J = nullptr);

}  // namespace lvicalib
