#include "factors/lidar_imu_pose_factor.h"

#include <Eigen/Dense>

#include "factors/right_quaternion_manifold.h"
#include "lvicalib/residuals/lidar_imu_pose.h"

namespace lvicalib {

LidarImuPoseFactor::LidarImuPoseFactor(const Pose& z, const Mat6& covariance) : z_(z) {
  Mat6 info = covariance.inverse();
  info = 0.5 * (info + info.transpose());
  sqrt_info_ = Eigen::LLT<Mat6>(info).matrixL().transpose();
}

bool LidarImuPoseFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  const Pose T_W_I1 = PoseFromBlock(x[0]), T_W_Ik = PoseFromBlock(x[1]), T_I_L = PoseFromBlock(x[2]);
  LidarImuPoseJacobians J;
  const Vec6 r = LidarImuPoseResidual(z_, T_W_I1, T_W_Ik, T_I_L, jacobians ? &J : nullptr);
  Eigen::Map<Vec6>{residuals} = sqrt_info_ * r;
  if (jacobians == nullptr) return true;
  using Row = Eigen::Matrix<double, 6, 7, Eigen::RowMajor>;
  if (jacobians[0]) Eigen::Map<Row>{jacobians[0]} = sqrt_info_ * J.d_r_d_T_W_I1 * PoseMinusJacobian(T_W_I1);
  if (jacobians[1]) Eigen::Map<Row>{jacobians[1]} = sqrt_info_ * J.d_r_d_T_W_Ik * PoseMinusJacobian(T_W_Ik);
  if (jacobians[2]) Eigen::Map<Row>{jacobians[2]} = sqrt_info_ * J.d_r_d_T_I_L * PoseMinusJacobian(T_I_L);
  return true;
}

}  // namespace lvicalib
