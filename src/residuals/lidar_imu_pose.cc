#include "lvicalib/residuals/lidar_imu_pose.h"

namespace lvicalib {

Vec6 LidarImuPoseResidual(const Pose& z, const Pose& T_W_I1, const Pose& T_W_Ik, const Pose& T_I_L,
                          LidarImuPoseJacobians* J) {
  const Mat3 R_1 = T_W_I1.R(), R_k = T_W_Ik.R(), R_X = T_I_L.R();
  const Vec3& t_X = T_I_L.t;
  const Mat3 R_M = R_1.transpose() * R_k;
  const Vec3 w = R_k * t_X + T_W_Ik.t - T_W_I1.t;
  const Mat3 R_h = R_X.transpose() * R_M * R_X;
  const Vec3 t_h = R_X.transpose() * (R_1.transpose() * w - t_X);
  Vec6 r;
  r.head<3>() = LogSO3(z.R().transpose() * R_h);
  r.tail<3>() = t_h - z.t;
  if (J) {
    const Mat3 Jri = RightJacobianInverseSO3(r.head<3>());
    const Mat3 I = Mat3::Identity();
    J->d_r_d_T_W_I1.setZero();
    J->d_r_d_T_W_Ik.setZero();
    J->d_r_d_T_I_L.setZero();
    J->d_r_d_T_W_I1.block<3, 3>(0, 0) = -Jri * R_h.transpose() * R_X.transpose();
    J->d_r_d_T_W_I1.block<3, 3>(3, 0) = R_X.transpose() * Skew(Vec3(R_1.transpose() * w));
    J->d_r_d_T_W_I1.block<3, 3>(3, 3) = -R_X.transpose() * R_1.transpose();
    J->d_r_d_T_W_Ik.block<3, 3>(0, 0) = Jri * R_X.transpose();
    J->d_r_d_T_W_Ik.block<3, 3>(3, 0) = -R_X.transpose() * R_1.transpose() * R_k * Skew(t_X);
    J->d_r_d_T_W_Ik.block<3, 3>(3, 3) = R_X.transpose() * R_1.transpose();
    J->d_r_d_T_I_L.block<3, 3>(0, 0) = Jri * (I - R_h.transpose());
    J->d_r_d_T_I_L.block<3, 3>(3, 0) = Skew(t_h);
    J->d_r_d_T_I_L.block<3, 3>(3, 3) = R_X.transpose() * (R_M - I);
  }
  return r;
}

RelativeScanPose RelativeScanPoseBetween(const Pose& z_T_L1_La, const Mat6& C_a, const Pose& z_T_L1_Lk,
                                         const Mat6& C_k, Mat6* J_a, Mat6* J_k) {
  RelativeScanPose out;
  out.z_T_La_Lk = z_T_L1_La.Inverse() * z_T_L1_Lk;
  const Mat3 R_a = z_T_L1_La.R();
  const Mat3 R = out.z_T_La_Lk.R();
  Mat6 Jk = Mat6::Zero(), Ja = Mat6::Zero();
  Jk.topLeftCorner<3, 3>().setIdentity();
  Jk.bottomRightCorner<3, 3>() = R_a.transpose();
  Ja.topLeftCorner<3, 3>() = -R.transpose();
  Ja.bottomLeftCorner<3, 3>() = Skew<double>(out.z_T_La_Lk.t);
  Ja.bottomRightCorner<3, 3>() = -R_a.transpose();
  out.covariance = Jk * C_k * Jk.transpose() + Ja * C_a * Ja.transpose();
  out.covariance = (0.5 * (out.covariance + out.covariance.transpose())).eval();  // eval: aliasing
  if (J_a) *J_a = Ja;
  if (J_k) *J_k = Jk;
  return out;
}

}  // namespace lvicalib
