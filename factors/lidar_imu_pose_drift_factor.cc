#include "factors/lidar_imu_pose_drift_factor.h"

#include <Eigen/Core>

namespace lvicalib {

LidarImuPoseDriftFactor::LidarImuPoseDriftFactor(const Pose& z, const Mat6& white_covariance,
                                                 const ClockShift& shift_1, const ClockShift& shift_k)
    : m_(z, white_covariance, "scan-pose factor (drift model)", shift_1, shift_k) {}

bool LidarImuPoseDriftFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  m_.Evaluate(x, x[4], residuals, jacobians);
  if (jacobians != nullptr && jacobians[4] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>{jacobians[4]} = -m_.sqrt_info;
  }
  return true;
}

}  // namespace lvicalib
