// Camera-LiDAR board plane (the paper's eq. 1; residuals/camera_lidar_plane.h,
// shared with the EKF): the board plane of scan i in L against the board
// plane of image j in C, through T_W_Ii, T_W_Ij, T_I_L, T_I_C.
//   Residual (4) = S r, r = CameraLidarPlaneResidual(...), S^T S = R^-1 with
//   R = J_planes Sigma_planes J_planes^T (+1e-12 I) evaluated once, at the
//   construction state: plane noise isotropic in angle for the normals,
//   metres for the distances.
//   Scan i was taken at its stamp plus dt_I_L, image j at its stamp plus
//   dt_I_C; the nodes hold the poses at the stamps plus the offsets they were
//   placed with (residuals/time_offset.h), entering through ClockShift::At.
//   Parameter blocks: T_W_Ii, T_W_Ij, T_I_L, T_I_C (7 / 6 each, PoseManifold),
//   dt_I_L, dt_I_C (1 each, s).
//   Jacobians: the residual function's tangent blocks (through the shifts)
//   times PoseMinusJacobian.
#pragma once

#include <ceres/sized_cost_function.h>

#include "lvicalib/residuals/camera_lidar_plane.h"
#include "lvicalib/residuals/time_offset.h"

namespace lvicalib {

struct PlaneNoise {
  double lidar_angle_rad = 0, lidar_distance_m = 0, camera_angle_rad = 0, camera_distance_m = 0;
};

class CameraLidarPlaneFactor final : public ceres::SizedCostFunction<4, 7, 7, 7, 7, 1, 1> {
 public:
  /// The poses are the linearization point of the noise mapping.
  CameraLidarPlaneFactor(const PlaneObservation& plane_L, const PlaneObservation& plane_C, const PlaneNoise& noise,
                         const Pose& T_W_Ii, const Pose& T_W_Ij, const Pose& T_I_L, const Pose& T_I_C,
                         const ClockShift& shift_i = ClockShift{}, const ClockShift& shift_j = ClockShift{});
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  PlaneObservation plane_L_, plane_C_;
  Eigen::Matrix4d sqrt_info_;
  ClockShift shift_i_, shift_j_;
};

}  // namespace lvicalib
