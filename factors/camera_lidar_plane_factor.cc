#include "factors/camera_lidar_plane_factor.h"

#include <Eigen/Dense>

#include "factors/right_quaternion_manifold.h"
#include "factors/sqrt_information.h"

namespace lvicalib {

CameraLidarPlaneFactor::CameraLidarPlaneFactor(const PlaneObservation& plane_L, const PlaneObservation& plane_C,
                                               const PlaneNoise& n, const Pose& T_W_Ii, const Pose& T_W_Ij,
                                               const Pose& T_I_L, const Pose& T_I_C, const ClockShift& shift_i,
                                               const ClockShift& shift_j)
    : plane_L_(plane_L), plane_C_(plane_C), shift_i_(shift_i), shift_j_(shift_j) {
  CameraLidarPlaneJacobians J;
  CameraLidarPlaneResidual(plane_L, plane_C, T_W_Ii, T_W_Ij, T_I_L, T_I_C, &J);
  const Eigen::Matrix4d R = CameraLidarPlaneResidualCovariance(J, plane_C.n, n.lidar, n.camera);
  ok_ = SqrtInformation<4>(R, "camera-LiDAR plane factor", &sqrt_info_, &failure_);
}

bool CameraLidarPlaneFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  const Pose node_i = PoseFromBlock(x[0]), node_j = PoseFromBlock(x[1]);
  const Pose T_I_L = PoseFromBlock(x[2]), T_I_C = PoseFromBlock(x[3]);
  Mat6 Si, Sj;
  Vec6 Di, Dj;
  const Pose T_W_Ii = shift_i_.At(node_i, x[4][0], &Si, &Di), T_W_Ij = shift_j_.At(node_j, x[5][0], &Sj, &Dj);
  CameraLidarPlaneJacobians J;
  const Vec4 r = CameraLidarPlaneResidual(plane_L_, plane_C_, T_W_Ii, T_W_Ij, T_I_L, T_I_C, jacobians ? &J : nullptr);
  Eigen::Map<Vec4>{residuals} = sqrt_info_ * r;
  if (jacobians == nullptr) return true;
  using Row = Eigen::Matrix<double, 4, 7, Eigen::RowMajor>;
  if (jacobians[0]) Eigen::Map<Row>{jacobians[0]} = sqrt_info_ * J.d_r_d_T_W_Ii * Si * PoseMinusJacobian(node_i);
  if (jacobians[1]) Eigen::Map<Row>{jacobians[1]} = sqrt_info_ * J.d_r_d_T_W_Ij * Sj * PoseMinusJacobian(node_j);
  if (jacobians[4]) Eigen::Map<Vec4>{jacobians[4]} = sqrt_info_ * J.d_r_d_T_W_Ii * Di;
  if (jacobians[5]) Eigen::Map<Vec4>{jacobians[5]} = sqrt_info_ * J.d_r_d_T_W_Ij * Dj;
  if (jacobians[2]) Eigen::Map<Row>{jacobians[2]} = sqrt_info_ * J.d_r_d_T_I_L * PoseMinusJacobian(T_I_L);
  if (jacobians[3]) Eigen::Map<Row>{jacobians[3]} = sqrt_info_ * J.d_r_d_T_I_C * PoseMinusJacobian(T_I_C);
  return true;
}

}  // namespace lvicalib
