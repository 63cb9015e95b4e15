#include "factors/lidar_imu_pose_drift_factor.h"

#include <Eigen/Dense>

#include "factors/lidar_imu_pose_factor.h"
#include "factors/sqrt_information.h"

namespace lvicalib {

LidarImuPoseDriftFactor::LidarImuPoseDriftFactor(const Pose& z, const Mat6& white_covariance,
                                                 const ClockShift& shift_1, const ClockShift& shift_k)
    : z_(z), shift_1_(shift_1), shift_k_(shift_k) {
  ok_ = SqrtInformation<6>(white_covariance, "scan-pose factor (drift model)", &sqrt_info_, &failure_);
}

bool LidarImuPoseDriftFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  EvaluateLidarImuPose(z_, sqrt_info_, shift_1_, shift_k_, x, x[4], residuals, jacobians);
  if (jacobians != nullptr && jacobians[4] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>{jacobians[4]} = -sqrt_info_;
  }
  return true;
}

}  // namespace lvicalib
