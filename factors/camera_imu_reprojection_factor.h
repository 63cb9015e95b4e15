// Camera-IMU reprojection of one board corner (DESIGN.md section 4; the
// residual and its Jacobians are residuals/camera_imu_reprojection.h, the
// same code the EKF's corner update calls).
//   Measurement: z (px), the corner detected in image j; X_W its position in
//   W = the board frame.
//   The image was taken at IMU time t_C + dt_I_C; node j holds T_W_Ij at
//   t_C + dt0 (residuals/time_offset.h): T = ClockShift::At(T_W_Ij, dt_I_C).
//   Residual (2) = (pi(T_I_C^-1 T^-1 X_W) - z) / sigma_px
//   Parameter blocks: T_W_Ij, T_I_C (7 / 6 each, PoseManifold), dt_I_C (1, s).
//   Jacobians: the residual function's tangent blocks (through the shift's
//   d T / d T_W_Ij and d T / d dt) times PoseMinusJacobian
//   (right_quaternion_manifold.h), over sigma_px.
//   Fails the evaluation (returns false) when the corner is behind the camera.
#pragma once

#include <ceres/sized_cost_function.h>

#include "lvicalib/camera_model.h"
#include "lvicalib/lie.h"
#include "lvicalib/residuals/time_offset.h"

namespace lvicalib {

class CameraImuReprojectionFactor final : public ceres::SizedCostFunction<2, 7, 7, 1> {
 public:
  /// `camera` must outlive the factor.
  CameraImuReprojectionFactor(const CameraModel* camera, const Vec3& X_W, const Eigen::Vector2d& z_px,
                              double sigma_px, const ClockShift& shift = ClockShift{});
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  const CameraModel* camera_;
  Vec3 X_W_;
  Eigen::Vector2d z_;
  double inv_sigma_;
  ClockShift shift_;
};

}  // namespace lvicalib
