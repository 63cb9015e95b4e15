// Camera-LiDAR residual family (DESIGN.md section 4.3; the seed paper's
// equation 1): the board plane seen by the LiDAR in scan i and by the camera
// in image j. The only family that touches both extrinsics. Shared by the
// EKF update and the Ceres factor.
//
// Measurements: [n_L, d_L] (scan i, in L) and [n_C, d_C] (image j, in C),
// planes n^T x + d = 0 with unit normals towards the sensor.
// Prediction: T = T_Cj_Li = T_I_C^-1 T_W_Ij^-1 T_W_Ii T_I_L, i.e.
//   R_T = R_C^T R_J^T R_I R_X,
//   p_T = R_C^T (s - t_C),  s = R_J^T q,  q = R_I t_X + t_I - t_J,
// with C = T_I_C, J = T_W_Ij, I = T_W_Ii, X = T_I_L.
// Residual (4):
//   r_R = n_C - R_T n_L                  (3, unit-less)
//   r_p = n_C^T p_T + d_C - d_L          (1, m)
// States (tangent [rotation; translation], right rotation perturbation,
// additive translation): T_W_Ii, T_W_Ij, T_I_L, T_I_C. A right perturbation
// e of R_T changes r_R by R_T [n_L]x e; each state's rotation perturbation d
// moves R_T on the right by: X: d; I: R_X^T d; J: -R_T^T R_C^T d; C: -R_T^T d.
// The translation part, d r_p = n_C^T d p_T:
//   d p_T / d theta_I = -R_C^T R_J^T R_I [t_X]x   d p_T / d t_I =  R_C^T R_J^T
//   d p_T / d theta_J =  R_C^T [s]x               d p_T / d t_J = -R_C^T R_J^T
//   d p_T / d theta_X =  0                        d p_T / d t_X =  R_C^T R_J^T R_I
//   d p_T / d theta_C =  [p_T]x                   d p_T / d t_C = -R_C^T
// Measurement Jacobians (to propagate the plane noise into the residual):
//   d r_R / d n_C = I, d r_R / d n_L = -R_T; d r_p / d n_C = p_T^T,
//   d r_p / d d_C = 1, d r_p / d d_L = -1.
// Caveat (DESIGN.md): [n_C, d_C] comes from the same corners as the
// camera-IMU family, so both together count that information twice.
#pragma once

#include <Eigen/Core>

#include "lvicalib/lie.h"

namespace lvicalib {

using Vec4 = Eigen::Matrix<double, 4, 1>;

struct PlaneObservation {
  Vec3 n = Vec3::UnitZ();  ///< unit normal towards the sensor
  double d = 0;            ///< distance of the plane from the sensor, m
};

struct CameraLidarPlaneJacobians {
  Eigen::Matrix<double, 4, 6> d_r_d_T_W_Ii, d_r_d_T_W_Ij, d_r_d_T_I_L, d_r_d_T_I_C;
  /// d r / d [n_L (3), d_L (1), n_C (3), d_C (1)]
  Eigen::Matrix<double, 4, 8> d_r_d_planes;
};

Vec4 CameraLidarPlaneResidual(const PlaneObservation& plane_L,
                              const PlaneObservation& plane_C,
                              const Pose& T_W_Ii,
                              const Pose& T_W_Ij,
                              const Pose& T_I_L,
                              const Pose& T_I_C,
                              CameraLidarPlaneJacobians* J = nullptr);

}  // namespace lvicalib
