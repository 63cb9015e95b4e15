#include "factors/lidar_imu_pose_factor.h"

#include <Eigen/Dense>

#include "factors/right_quaternion_manifold.h"
#include "factors/sqrt_information.h"
#include "lvicalib/residuals/lidar_imu_pose.h"

namespace lvicalib {

LidarImuPoseMeasurement::LidarImuPoseMeasurement(const Pose& z_T_L1_Lk, const Mat6& covariance, const char* what,
                                                 const ClockShift& s1, const ClockShift& sk)
    : z(z_T_L1_Lk), shift_1(s1), shift_k(sk) {
  ok = SqrtInformation<6>(covariance, what, &sqrt_info, &failure);
}

void LidarImuPoseMeasurement::Evaluate(double const* const* x, const double* drift, double* residuals,
                                       double** jacobians) const {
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

LidarImuPoseFactor::LidarImuPoseFactor(const Pose& z, const Mat6& covariance, const ClockShift& shift_1,
                                       const ClockShift& shift_k)
    : m_(z, covariance, "scan-pose factor", shift_1, shift_k) {}

bool LidarImuPoseFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  m_.Evaluate(x, nullptr, residuals, jacobians);
  return true;
}

}  // namespace lvicalib
