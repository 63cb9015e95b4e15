#include "factors/camera_imu_reprojection_factor.h"

#include "factors/right_quaternion_manifold.h"
#include "lvicalib/residuals/camera_imu_reprojection.h"

namespace lvicalib {

CameraImuReprojectionFactor::CameraImuReprojectionFactor(const CameraModel* camera, const Vec3& X_W,
                                                         const Eigen::Vector2d& z, double sigma_px,
                                                         const ClockShift& shift)
    : camera_(camera), X_W_(X_W), z_(z), inv_sigma_(1.0 / sigma_px), shift_(shift) {}

bool CameraImuReprojectionFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  const Pose T_W_Ij = PoseFromBlock(x[0]), T_I_C = PoseFromBlock(x[1]);
  Mat6 J_shift;
  Vec6 J_dt;
  const Pose T_W_I = shift_.At(T_W_Ij, x[2][0], &J_shift, &J_dt);
  Eigen::Vector2d r;
  ReprojectionJacobians J;
  if (!CameraImuReprojectionResidual(*camera_, X_W_, z_, T_W_I, T_I_C, &r, jacobians ? &J : nullptr)) return false;
  Eigen::Map<Eigen::Vector2d>{residuals} = inv_sigma_ * r;
  if (jacobians == nullptr) return true;
  using Row = Eigen::Matrix<double, 2, 7, Eigen::RowMajor>;
  if (jacobians[0]) {
    Eigen::Map<Row>{jacobians[0]} = inv_sigma_ * J.d_r_d_T_W_I * J_shift * PoseMinusJacobian(T_W_Ij);
  }
  if (jacobians[2]) Eigen::Map<Eigen::Vector2d>{jacobians[2]} = inv_sigma_ * J.d_r_d_T_W_I * J_dt;
  if (jacobians[1]) Eigen::Map<Row>{jacobians[1]} = inv_sigma_ * J.d_r_d_T_I_C * PoseMinusJacobian(T_I_C);
  return true;
}

}  // namespace lvicalib
