// IMU preintegration factor between nodes i and j (Forster et al. 2017,
// F(45); preintegration and its covariance in imu_preintegration.h).
//
// Parameter blocks (ambient / tangent):
//   T_W_Ii  [q xyzw, t] 7 / 6 (PoseManifold)   vb_i [v_W, b_g, b_a] 9 / 9
//   T_W_Ij  7 / 6                               vb_j 9 / 9 (only v_j enters)
//   g_W     3 / 2 (SphereManifold<3>, |g| fixed)
// Residual (9) = sqrt_info * [r_R; r_v; r_p], with dbg = b_gi - b_g0 and
// the bias-corrected deltas dR, dv, dp of ImuPreintegration:
//   r_R = Log(dR^T R_i^T R_j)
//   r_v = R_i^T (v_j - v_i - g dt) - dv
//   r_p = R_i^T (p_j - p_i - v_i dt - 1/2 g dt^2) - dp
// Tangent Jacobians (right rotation perturbation, additive p, v, b, g):
//   dr_R/dth_i = -Jr^-1(r_R) R_j^T R_i          dr_R/dth_j = Jr^-1(r_R)
//   dr_R/db_g  = -Jr^-1(r_R) Exp(r_R)^T Jr(dR/dbg dbg) dR/dbg
//   dr_v/dth_i = [R_i^T (v_j - v_i - g dt)]x    dr_v/dv_i = -R_i^T, dr_v/dv_j = R_i^T
//   dr_v/db_g  = -dv/dbg, dr_v/db_a = -dv/dba,  dr_v/dg = -R_i^T dt
//   dr_p/dth_i = [R_i^T (p_j - p_i - v_i dt - 1/2 g dt^2)]x
//   dr_p/dp_i  = -R_i^T, dr_p/dp_j = R_i^T,     dr_p/dv_i = -R_i^T dt
//   dr_p/db_g  = -dp/dbg, dr_p/db_a = -dp/dba,  dr_p/dg = -1/2 R_i^T dt^2
// Pose blocks get J_tangent * PoseMinusJacobian (right_quaternion_manifold.h);
// the gravity block's Jacobian is with respect to the ambient g_W.
// Noise: the preintegrated covariance (9x9, rad, m/s, m).
#pragma once

#include <string>

#include <memory>

#include <ceres/sized_cost_function.h>

#include "factors/imu_preintegration.h"

namespace lvicalib {

class ImuPreintegrationFactor final : public ceres::SizedCostFunction<9, 7, 9, 7, 9, 3> {
 public:
  /// `preintegration` must outlive the factor (the problem re-integrates it
  /// in place when the biases move).
  explicit ImuPreintegrationFactor(const ImuPreintegration* preintegration);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// False when the noise covariance could not be factorised (failure() says
  /// why); such a factor must not be added to a problem.
  bool ok() const { return ok_; }
  const std::string& failure() const { return failure_; }

  /// Unwhitened residual and tangent Jacobians (9x6, 9x9, 9x6, 9x9, 9x3), for tests.
  static Eigen::Matrix<double, 9, 1> Residual(const ImuPreintegration& p, const Pose& T_W_Ii,
                                              const Eigen::Matrix<double, 9, 1>& vb_i, const Pose& T_W_Ij,
                                              const Eigen::Matrix<double, 9, 1>& vb_j, const Vec3& g_W,
                                              Eigen::Matrix<double, 9, 6>* J_T_i, Eigen::Matrix<double, 9, 9>* J_vb_i,
                                              Eigen::Matrix<double, 9, 6>* J_T_j, Eigen::Matrix<double, 9, 9>* J_vb_j,
                                              Eigen::Matrix<double, 9, 3>* J_g);

 private:
  bool ok_ = false;
  std::string failure_;
  const ImuPreintegration* p_;
  Mat9 sqrt_info_;
};

}  // namespace lvicalib
