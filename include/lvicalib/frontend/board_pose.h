// The pose of a planar board from its corners in one image: a homography
// initialisation on undistorted coordinates, refined by Levenberg-Marquardt
// on the pixel reprojection error through the project's CameraModel (so the
// same projection as the calibration's residuals, for every lens model).
//
// Residual per corner i: r_i = pi(R_C_B X_i + t_C_B) - z_i (2, px).
// Perturbation (lie.h): R_C_B <- R_C_B Exp(dtheta), t_C_B <- t_C_B + dt, so
//   d r_i / d dtheta = J_pi(p_i) (-R_C_B [X_i]x),   d r_i / d dt = J_pi(p_i).
// Covariance of [dtheta; dt] = sigma^2 (J^T J)^-1 with sigma^2 estimated from
// the residuals (sum r^2 / (2n - 6)).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "lvicalib/camera_model.h"
#include "lvicalib/lie.h"
#include "lvicalib/residuals/camera_lidar_plane.h"
#include "lvicalib/status.h"

namespace lvicalib {

struct BoardPose {
  Pose T_C_B;
  double rms_px = 0.0;  ///< RMS over the corners of the 2-D reprojection error |r_i|, px
  Mat6 covariance = Mat6::Zero();
  int iterations = 0;
};

/// Plane of the board z_B = 0 in C as n^T x + d = 0 with the unit normal
/// pointing towards the camera, so d > 0 is the camera's distance to it
/// (DESIGN.md section 2). A checkerboard's z axis points away from the
/// camera, an AprilGrid's (Kalibr's frame) towards it: n_C = -+z_B, whichever
/// makes d_C > 0.
inline void BoardPlaneInCamera(const Pose& T_C_B, Vec3* n_C, double* d_C) {
  const Vec3 z_B_in_C = T_C_B.R().col(2);
  const double s = z_B_in_C.dot(T_C_B.t) >= 0 ? 1.0 : -1.0;
  *n_C = -s * z_B_in_C;
  *d_C = s * z_B_in_C.dot(T_C_B.t);
}

/// The covariance of the board plane [n_C, d_C] from the covariance of the
/// board pose (6x6 [dtheta; dt], perturbation above): with R = R_C_B,
/// t = t_C_B, e3 = z_B (for z_B towards the camera, n and d both change
/// sign, and so does J, which leaves J P J^T as it is),
///   d n_C = R [e3]x dtheta,   d d_C = -t^T R [e3]x dtheta + (R e3)^T dt,
/// so the tilt-distance correlation of the pose carries over.
inline PlaneCovariance BoardPlaneCovarianceInCamera(const Pose& T_C_B, const Mat6& covariance) {
  const Mat3 R = T_C_B.R();
  const Mat3 Re3x = R * Skew(Vec3(Vec3::UnitZ()));
  Eigen::Matrix<double, 4, 6> J = Eigen::Matrix<double, 4, 6>::Zero();
  J.block<3, 3>(0, 0) = Re3x;
  J.block<1, 3>(3, 0) = -T_C_B.t.transpose() * Re3x;
  J.block<1, 3>(3, 3) = R.col(2).transpose();
  return J * covariance * J.transpose();
}

/// Needs >= 4 corners, not all collinear. Fails with a reason when the
/// homography is degenerate or the board ends up behind the camera.
StatusOr<BoardPose> SolveBoardPose(const CameraModel& camera,
                                   const std::vector<Vec3>& X_B,
                                   const std::vector<Eigen::Vector2d>& z_px);

}  // namespace lvicalib
