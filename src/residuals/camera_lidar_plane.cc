#include "lvicalib/residuals/camera_lidar_plane.h"

namespace lvicalib {

Vec4 CameraLidarPlaneResidual(const PlaneObservation& L, const PlaneObservation& C, const Pose& T_W_Ii,
                              const Pose& T_W_Ij, const Pose& T_I_L, const Pose& T_I_C,
                              CameraLidarPlaneJacobians* J) {
  const Mat3 R_I = T_W_Ii.R(), R_J = T_W_Ij.R(), R_X = T_I_L.R(), R_C = T_I_C.R();
  const Vec3 q = R_I * T_I_L.t + T_W_Ii.t - T_W_Ij.t;
  const Vec3 s = R_J.transpose() * q;
  const Vec3 p_T = R_C.transpose() * (s - T_I_C.t);
  const Mat3 R_T = R_C.transpose() * R_J.transpose() * R_I * R_X;
  Vec4 r;
  r.head<3>() = C.n - R_T * L.n;
  r(3) = C.n.dot(p_T) + C.d - L.d;
  if (J) {
    const Mat3 A = R_T * Skew(L.n);  // d r_R / d (right perturbation of R_T)
    const Eigen::RowVector3d nC = C.n.transpose();
    const Mat3 RCt = R_C.transpose(), RJt = R_J.transpose();
    auto fill = [&](Eigen::Matrix<double, 4, 6>* out, const Mat3& rot_R, const Mat3& rot_p, const Mat3& trans_p) {
      out->block<3, 3>(0, 0) = A * rot_R;
      out->block<3, 3>(0, 3).setZero();
      out->block<1, 3>(3, 0) = nC * rot_p;
      out->block<1, 3>(3, 3) = nC * trans_p;
    };
    fill(&J->d_r_d_T_W_Ii, R_X.transpose(), -RCt * RJt * R_I * Skew(T_I_L.t), RCt * RJt);
    fill(&J->d_r_d_T_W_Ij, -R_T.transpose() * RCt, RCt * Skew(s), -RCt * RJt);
    fill(&J->d_r_d_T_I_L, Mat3::Identity(), Mat3::Zero(), RCt * RJt * R_I);
    fill(&J->d_r_d_T_I_C, -R_T.transpose(), Skew(p_T), -RCt);
    J->d_r_d_planes.setZero();
    J->d_r_d_planes.block<3, 3>(0, 0) = -R_T;               // n_L
    J->d_r_d_planes(3, 3) = -1.0;                           // d_L
    J->d_r_d_planes.block<3, 3>(0, 4) = Mat3::Identity();   // n_C
    J->d_r_d_planes.block<1, 3>(3, 4) = p_T.transpose();    // n_C in r_p
    J->d_r_d_planes(3, 7) = 1.0;                            // d_C
  }
  return r;
}

PlaneCovariance PlaneCovarianceAboutPoint(const Vec3& c, const Mat3& S_tilt, double var_c_m2) {
  PlaneCovariance P = PlaneCovariance::Zero();
  const Vec3 Sc = S_tilt * c;
  P.block<3, 3>(0, 0) = S_tilt;
  P.block<3, 1>(0, 3) = -Sc;
  P.block<1, 3>(3, 0) = -Sc.transpose();
  P(3, 3) = c.dot(Sc) + var_c_m2;
  return P;
}

PlaneCovariance IsotropicPlaneCovariance(const Vec3& n, const Vec3& c, double sigma_angle_rad,
                                         double sigma_distance_m) {
  const Mat3 tangent = Mat3::Identity() - n * n.transpose();
  return PlaneCovarianceAboutPoint(c, sigma_angle_rad * sigma_angle_rad * tangent,
                                   sigma_distance_m * sigma_distance_m);
}

Eigen::Matrix4d CameraLidarPlaneResidualCovariance(const CameraLidarPlaneJacobians& J, const Vec3& n_C,
                                                   const PlaneCovariance& cov_L, const PlaneCovariance& cov_C) {
  Eigen::Matrix<double, 8, 8> Rm = Eigen::Matrix<double, 8, 8>::Zero();
  Rm.block<4, 4>(0, 0) = cov_L;
  Rm.block<4, 4>(4, 4) = cov_C;
  Eigen::Matrix4d R = J.d_r_d_planes * Rm * J.d_r_d_planes.transpose();
  R = (0.5 * (R + R.transpose())).eval();  // eval: the transpose aliases R
  // r_R's component along n_C is second order (1 - cos of the angle between
  // the normals): the planes' covariances give it no variance, and a tiny
  // one there turns angle^2 / 2 into a large whitened residual that pulls
  // the rotations. It gets the mean variance of the two tangent directions.
  const Vec3 n = n_C.normalized();
  const Mat3 tangent = Mat3::Identity() - n * n.transpose();
  const double tangent_var = 0.5 * (tangent * R.block<3, 3>(0, 0) * tangent).trace();
  R.block<3, 3>(0, 0) += tangent_var * n * n.transpose();
  R.diagonal().array() += 1e-12;
  return R;
}

}  // namespace lvicalib
