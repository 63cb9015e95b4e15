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
// Noise model: each plane's [n (3), d] has a full 4x4 covariance of rank 3
// (PlaneCovariance). A plane is known through a point c on it (the centroid
// of the LiDAR's inliers, the board's centre for the camera) and its normal:
// a tilt dn (in the normal's tangent plane, covariance S) about c moves d by
// -dn^T c, so
//   Cov(n) = S,  Cov(n, d) = -S c,  Var(d) = c^T S c + var_c,
// var_c the variance of c along the normal. Giving d only var_c (as
// DESIGN.md 4.3 did) drops the c^T S c term, which dominates for a board
// seen off its normal (c's in-plane offset from the foot of the
// perpendicular is metres: a 0.3 degree tilt moves d by 16 mm at 3 m).
// Dropping only the correlation Cov(n, d) keeps each marginal right
// (MeasurementModelOptions::kIndependent, the default).
// Residual covariance: R = J_planes blockdiag(Cov_L, Cov_C) J_planes^T. r_R
// has 3 rows for 2 DoF: its component along n_C is second order (1 - cos of
// the angle between the normals) and the planes give it no variance; it gets
// the mean variance of r_R's two tangent directions, so it carries no
// spurious weight (with 1e-12 there, as a rank-2 normal covariance would
// leave it, angle^2 / 2 became a large whitened residual that pulled
// T_I_L's yaw by 0.05 degrees on the short suite).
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

/// Covariance of a plane's [n (3), d]: rotation-about-a-point model above.
using PlaneCovariance = Eigen::Matrix4d;

/// The covariance of [n, d] for a plane through `c` whose tilt has
/// covariance `S_tilt` (3x3, in the normal's tangent plane: S n = 0) and
/// whose point c moves along n with variance `var_c_m2`.
PlaneCovariance PlaneCovarianceAboutPoint(const Vec3& c, const Mat3& S_tilt, double var_c_m2);

/// An isotropic tilt of 1-sigma `sigma_angle_rad` about `c` and a shift of
/// 1-sigma `sigma_distance_m` along n (for noise the fit statistics do not
/// see; both 0 gives zero).
PlaneCovariance IsotropicPlaneCovariance(const Vec3& n, const Vec3& c, double sigma_angle_rad,
                                         double sigma_distance_m);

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

/// R = J_planes blockdiag(cov_L, cov_C) J_planes^T, plus, along n_C in
/// r_R's rows, the mean variance of its two tangent directions (see above).
Eigen::Matrix4d CameraLidarPlaneResidualCovariance(const CameraLidarPlaneJacobians& J, const Vec3& n_C,
                                                   const PlaneCovariance& cov_L, const PlaneCovariance& cov_C);

}  // namespace lvicalib
