// Camera-LiDAR board plane (the paper's eq. 1; residuals/camera_lidar_plane.h,
// shared with the EKF): the board plane of scan i in L against the board
// plane of image j in C, through T_W_Ii, T_W_Ij, T_I_L, T_I_C.
//   Residual (4) = S r, r = CameraLidarPlaneResidual(...), S^T S = R^-1 with
//   R = CameraLidarPlaneResidualCovariance (the planes' 4x4 covariances
//   mapped through the measurement Jacobians) evaluated once, at the
//   construction state.
//   Scan i was taken at its stamp plus dt_I_L, image j at its stamp plus
//   dt_I_C; the nodes hold the poses at the stamps plus the offsets they were
//   placed with (residuals/time_offset.h), entering through ClockShift::At.
//   Parameter blocks: T_W_Ii, T_W_Ij, T_I_L, T_I_C (7 / 6 each, PoseManifold),
//   dt_I_L, dt_I_C (1 each, s).
//   Jacobians: the residual function's tangent blocks (through the shifts)
//   times PoseMinusJacobian.
#pragma once

#include <string>

#include <ceres/sized_cost_function.h>

#include "lvicalib/residuals/camera_lidar_plane.h"
#include "lvicalib/residuals/time_offset.h"

namespace lvicalib {

/// The covariances of [n_L, d_L] and [n_C, d_C] (residuals/camera_lidar_plane.h).
struct PlaneNoise {
  PlaneCovariance lidar = PlaneCovariance::Zero(), camera = PlaneCovariance::Zero();
};

class CameraLidarPlaneFactor final : public ceres::SizedCostFunction<4, 7, 7, 7, 7, 1, 1> {
 public:
  /// The poses are the linearization point of the noise mapping.
  CameraLidarPlaneFactor(const PlaneObservation& plane_L, const PlaneObservation& plane_C, const PlaneNoise& noise,
                         const Pose& T_W_Ii, const Pose& T_W_Ij, const Pose& T_I_L, const Pose& T_I_C,
                         const ClockShift& shift_i = ClockShift{}, const ClockShift& shift_j = ClockShift{});
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// False when the noise covariance could not be factorised (failure() says
  /// why); such a factor must not be added to a problem.
  bool ok() const { return ok_; }
  const std::string& failure() const { return failure_; }

 private:
  bool ok_ = false;
  std::string failure_;
  PlaneObservation plane_L_, plane_C_;
  Eigen::Matrix4d sqrt_info_;
  ClockShift shift_i_, shift_j_;
};

}  // namespace lvicalib
