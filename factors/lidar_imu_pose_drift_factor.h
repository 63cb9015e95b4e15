// The scan-pose factor with the map's drift as a state (DESIGN.md section 4;
// residuals/lidar_imu_pose.h, "The drift as a state"; BatchOptions::
// scan_pose_drift).
//   Measurement: z = T_L1_Lk from scan-to-map matching, with the sweep's own
//   (white) covariance Sigma_w (6x6, [rotation; translation]).
//   Residual (6) = S (r(T_W_I1, T_W_Ik, T_I_L, dt_I_L) - d_k), r the
//   LidarImuPoseFactor's (h minus z), d_k the drift at sweep k in r's
//   tangent, S^T S = Sigma_w^-1.
//   Parameter blocks: T_W_I1, T_W_Ik, T_I_L (7 each, PoseManifold),
//   dt_I_L (1, s), d_k (6, Euclidean).
//   Jacobians: the LidarImuPoseFactor's for the first four blocks
//   (LidarImuPoseMeasurement::Evaluate); d / d d_k = -S.
#pragma once

#include <string>

#include <ceres/sized_cost_function.h>

#include "factors/lidar_imu_pose_factor.h"

namespace lvicalib {

class LidarImuPoseDriftFactor final : public ceres::SizedCostFunction<6, 7, 7, 7, 1, 6> {
 public:
  LidarImuPoseDriftFactor(const Pose& z_T_L1_Lk, const Mat6& white_covariance, const ClockShift& shift_1 = ClockShift{},
                          const ClockShift& shift_k = ClockShift{});
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// False when the noise covariance could not be factorised (failure() says
  /// why); such a factor must not be added to a problem.
  bool ok() const { return m_.ok; }
  const std::string& failure() const { return m_.failure; }

 private:
  LidarImuPoseMeasurement m_;
};

}  // namespace lvicalib
