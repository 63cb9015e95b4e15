#include "lvicalib/residuals/camera_imu_reprojection.h"

namespace lvicalib {

bool CameraImuReprojectionResidual(const CameraModel& camera, const Vec3& X_W,
                                   const Eigen::Vector2d& z, const Pose& T_W_I, const Pose& T_I_C,
                                   Eigen::Vector2d* r, ReprojectionJacobians* J) {
  const Mat3 R_W_I = T_W_I.R(), R_I_C = T_I_C.R();
  const Vec3 p_I = R_W_I.transpose() * (X_W - T_W_I.t);
  const Vec3 p_C = R_I_C.transpose() * (p_I - T_I_C.t);
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J_pi;
  if (!camera.Project(p_C, &uv, J ? &J_pi : nullptr)) return false;
  *r = uv - z;
  if (J) {
    const Eigen::Matrix<double, 2, 3> A = J_pi * R_I_C.transpose();
    J->d_r_d_T_W_I.leftCols<3>() = A * Skew(p_I);
    J->d_r_d_T_W_I.rightCols<3>() = -A * R_W_I.transpose();
    J->d_r_d_T_I_C.leftCols<3>() = J_pi * Skew(p_C);
    J->d_r_d_T_I_C.rightCols<3>() = -A;
  }
  return true;
}

}  // namespace lvicalib
