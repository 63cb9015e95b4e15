// LiDAR-IMU relative pose of scan k against the first scan (DESIGN.md
// section 4; residuals/lidar_imu_pose.h, shared with the EKF).
//   Measurement: z = T_L1_Lk from scan-to-map matching, covariance Sigma_z
//   (6x6, [rotation; translation]).
//   Prediction: h = T_I_L^-1 T_W_I1^-1 T_W_Ik T_I_L; residual (6) =
//   S (h minus z) on SO(3) x R^3, S^T S = Sigma_z^-1 (Sigma_z is the
//   residual's own covariance, as in the EKF: residuals/lidar_imu_pose.h).
//   Both sweeps were taken at their stamps plus dt_I_L; nodes 1 and k hold
//   the poses at the stamps plus the offsets they were placed with
//   (residuals/time_offset.h): T_W_I1 and T_W_Ik enter through
//   ClockShift::At(., dt_I_L).
//   Parameter blocks: T_W_I1, T_W_Ik, T_I_L (7 / 6 each, PoseManifold), dt_I_L (1, s).
//   Jacobians: the residual function's tangent blocks (through the shifts)
//   times PoseMinusJacobian; d r / d dt_I_L sums both shifts.
#pragma once

#include <string>

#include <ceres/sized_cost_function.h>

#include "lvicalib/lie.h"
#include "lvicalib/residuals/time_offset.h"

namespace lvicalib {

/// A scan pose as the scan-pose factors hold it (this one and
/// LidarImuPoseDriftFactor): the measurement, its whitening and the two
/// nodes' clock shifts.
struct LidarImuPoseMeasurement {
  /// `what` names the factor in the failure of a covariance that cannot be
  /// factorised (ok false).
  LidarImuPoseMeasurement(const Pose& z_T_L1_Lk, const Mat6& covariance, const char* what, const ClockShift& shift_1,
                          const ClockShift& shift_k);
  /// The residual sqrt_info (r - drift) (r as above; `drift` (6) null:
  /// none) and the Jacobians of the first four blocks x[0..3] (those of
  /// `jacobians` that are not null).
  void Evaluate(double const* const* x, const double* drift, double* residuals, double** jacobians) const;

  bool ok = false;
  std::string failure;
  Pose z;
  Mat6 sqrt_info;
  ClockShift shift_1, shift_k;
};

class LidarImuPoseFactor final : public ceres::SizedCostFunction<6, 7, 7, 7, 1> {
 public:
  LidarImuPoseFactor(const Pose& z_T_L1_Lk, const Mat6& covariance, const ClockShift& shift_1 = ClockShift{},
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
