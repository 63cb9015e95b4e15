#include "factors/lidar_imu_pose_factor.h"

#include <Eigen/Dense>

#include "factors/right_quaternion_manifold.h"
#include "factors/sqrt_information.h"
#include "lvicalib/residuals/lidar_imu_pose.h"

namespace lvicalib {

LidarImuPoseFactor::LidarImuPoseFactor(const Pose& z, const Mat6& covariance, const ClockShift& shift_1,
                                       const ClockShift& shift_k)
    : z_(z), shift_1_(shift_1), shift_k_(shift_k) {
  ok_ = SqrtInformation<6>(covariance, "scan-pose factor", &sqrt_info_, &failure_);
}

void EvaluateLidarImuPose(const Pose& z, const Mat6& sqrt_info, const ClockShift& shift_1, const ClockShift& shift_k,
                          double const* const* x, const double* drift, double* residuals, double** jacobians) {
  const Pose node_1 = PoseFromBlock(x[0]), node_k = PoseFromBlock(x[1]), T_I_L = PoseFromBlock(x[2]);
  const double dt_I_L = x[3][0];
  Mat6 S1, Sk;
  Vec6 D1, Dk;
  const Pose T_W_I1 = shift_1.At(node_1, dt_I_L, &S1, &D1), T_W_Ik = shift_k.At(node_k, dt_I_L, &Sk, &Dk);
  LidarImuPoseJacobians J;
  Vec6 r = LidarImuPoseResidual(z, T_W_I1, T_W_Ik, T_I_L, jacobians ? &J : nullptr);
  if (drift != nullptr) r -= Eigen::Map<const Vec6>(drift);
  Eigen::Map<Vec6>{residuals} = sqrt_info * r;
  if (jacobians == nullptr) return;
  using Row = Eigen::Matrix<double, 6, 7, Eigen::RowMajor>;
  if (jacobians[0]) Eigen::Map<Row>{jacobians[0]} = sqrt_info * J.d_r_d_T_W_I1 * S1 * PoseMinusJacobian(node_1);
  if (jacobians[1]) Eigen::Map<Row>{jacobians[1]} = sqrt_info * J.d_r_d_T_W_Ik * Sk * PoseMinusJacobian(node_k);
  if (jacobians[3]) Eigen::Map<Vec6>{jacobians[3]} = sqrt_info * (J.d_r_d_T_W_I1 * D1 + J.d_r_d_T_W_Ik * Dk);
  if (jacobians[2]) Eigen::Map<Row>{jacobians[2]} = sqrt_info * J.d_r_d_T_I_L * PoseMinusJacobian(T_I_L);
}

bool LidarImuPoseFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  EvaluateLidarImuPose(z_, sqrt_info_, shift_1_, shift_k_, x, nullptr, residuals, jacobians);
  return true;
}

}  // namespace lvicalib
