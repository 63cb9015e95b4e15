// The error-state EKF in camera-IMU mode (DESIGN.md section 5, the paper's
// individual camera-IMU baseline): IMU pose, velocity, biases, gravity
// direction and T_I_C, updated with the board corners of each image. The
// joint filter adds T_I_L, the first-scan clone and the other two families.
//
// Error state (23), right rotation perturbations (lie.h):
//   [dtheta_W_I, dp_W_I, dv_W, db_g, db_a] (15) | dg (2) | dT_I_C (6)
// Gravity: g_W = |g| u, u on the unit sphere, u <- normalize(u + B dg) with
// B an orthonormal basis of the plane orthogonal to u. It enters the IMU
// error dynamics as dv' = ... + |g| B dg.
// Update: innovation y = -r (r = h - z, residuals/camera_imu_reprojection.h),
// H = d r / d x, S = H P H^T + sigma^2 I, a chi-square gate on y^T S^-1 y,
// Joseph form P = (I - K H) P (I - K H)^T + K R K^T.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "lvicalib/camera_model.h"
#include "lvicalib/ekf/imu_propagation.h"

namespace lvicalib {

class CameraImuEkf {
 public:
  static constexpr int kDim = 23;
  using MatX = Eigen::Matrix<double, kDim, kDim>;

  struct Options {
    double pixel_sigma = 0.5;      ///< corner noise, px
    double gate_probability = 0.999;
  };

  CameraImuEkf(const ImuState& imu, const Vec3& g_W, const Pose& T_I_C, const MatX& P0,
               const ImuNoise& noise, const Options& options);

  void Propagate(const ImuSample& a, const ImuSample& b);
  /// One image's corners (ids into X_W). Returns false when gated out.
  bool UpdateCorners(const CameraModel& camera, const std::vector<Vec3>& X_W,
                     const std::vector<Eigen::Vector2d>& z_px);

  const ImuState& imu() const { return imu_; }
  const Pose& T_I_C() const { return T_I_C_; }
  Vec3 g_W() const { return g_norm_ * u_; }
  const MatX& P() const { return P_; }
  int updates() const { return updates_; }
  int rejected() const { return rejected_; }

 private:
  Eigen::Matrix<double, 3, 2> GravityBasis() const;

  ImuState imu_;
  Vec3 u_;
  double g_norm_;
  Pose T_I_C_;
  MatX P_;
  ImuNoise noise_;
  Options options_;
  int updates_ = 0, rejected_ = 0;
};

/// Chi-square quantile for `dof` degrees of freedom (Wilson-Hilferty).
double ChiSquareQuantile(int dof, double probability);

}  // namespace lvicalib
