#include "factors/imu_preintegration_factor.h"

#include <Eigen/Dense>

#include "factors/right_quaternion_manifold.h"
#include "factors/sqrt_information.h"

namespace lvicalib {

ImuPreintegrationFactor::ImuPreintegrationFactor(const ImuPreintegration* p) : p_(p) {
  ok_ = SqrtInformation<9>(p->covariance(), "IMU preintegration factor", &sqrt_info_, &failure_);
}

Eigen::Matrix<double, 9, 1> ImuPreintegrationFactor::Residual(
    const ImuPreintegration& p, const Pose& T_i, const Eigen::Matrix<double, 9, 1>& vb_i, const Pose& T_j,
    const Eigen::Matrix<double, 9, 1>& vb_j, const Vec3& g, Eigen::Matrix<double, 9, 6>* J_T_i,
    Eigen::Matrix<double, 9, 9>* J_vb_i, Eigen::Matrix<double, 9, 6>* J_T_j, Eigen::Matrix<double, 9, 9>* J_vb_j,
    Eigen::Matrix<double, 9, 3>* J_g) {
  const double dt = p.dt();
  const Vec3 v_i = vb_i.segment<3>(0), b_g = vb_i.segment<3>(3), b_a = vb_i.segment<3>(6);
  const Vec3 v_j = vb_j.segment<3>(0);
  const Mat3 Ri_T = T_i.R().transpose();
  const Quat dR = p.DeltaR(b_g);
  const Vec3 dv_world = v_j - v_i - g * dt;
  const Vec3 dp_world = T_j.t - T_i.t - v_i * dt - 0.5 * g * dt * dt;
  Eigen::Matrix<double, 9, 1> r;
  const Vec3 r_R = LogQuat<double>(dR.conjugate() * T_i.q.conjugate() * T_j.q);
  r.segment<3>(0) = r_R;
  r.segment<3>(3) = Ri_T * dv_world - p.DeltaV(b_g, b_a);
  r.segment<3>(6) = Ri_T * dp_world - p.DeltaP(b_g, b_a);
  const Mat3 Jri = RightJacobianInverseSO3(r_R);
  if (J_T_i) {
    J_T_i->setZero();
    J_T_i->block<3, 3>(0, 0) = -Jri * (T_j.R().transpose() * T_i.R());
    J_T_i->block<3, 3>(3, 0) = Skew(Vec3(Ri_T * dv_world));
    J_T_i->block<3, 3>(6, 0) = Skew(Vec3(Ri_T * dp_world));
    J_T_i->block<3, 3>(6, 3) = -Ri_T;
  }
  if (J_T_j) {
    J_T_j->setZero();
    J_T_j->block<3, 3>(0, 0) = Jri;
    J_T_j->block<3, 3>(6, 3) = Ri_T;
  }
  if (J_vb_i) {
    J_vb_i->setZero();
    const Vec3 corr = p.dR_dbg() * (b_g - p.b_g0());
    J_vb_i->block<3, 3>(0, 3) =
        -Jri * ExpSO3(r_R).transpose() * RightJacobianSO3(corr) * p.dR_dbg();
    J_vb_i->block<3, 3>(3, 0) = -Ri_T;
    J_vb_i->block<3, 3>(3, 3) = -p.dv_dbg();
    J_vb_i->block<3, 3>(3, 6) = -p.dv_dba();
    J_vb_i->block<3, 3>(6, 0) = -Ri_T * dt;
    J_vb_i->block<3, 3>(6, 3) = -p.dp_dbg();
    J_vb_i->block<3, 3>(6, 6) = -p.dp_dba();
  }
  if (J_vb_j) {
    J_vb_j->setZero();
    J_vb_j->block<3, 3>(3, 0) = Ri_T;
  }
  if (J_g) {
    J_g->setZero();
    J_g->block<3, 3>(3, 0) = -Ri_T * dt;
    J_g->block<3, 3>(6, 0) = -0.5 * Ri_T * dt * dt;
  }
  return r;
}

bool ImuPreintegrationFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  const Pose T_i = PoseFromBlock(x[0]), T_j = PoseFromBlock(x[2]);
  const Eigen::Map<const Eigen::Matrix<double, 9, 1>> vb_i(x[1]), vb_j(x[3]);
  const Eigen::Map<const Vec3> g(x[4]);
  Eigen::Matrix<double, 9, 6> J_T_i, J_T_j;
  Eigen::Matrix<double, 9, 9> J_vb_i, J_vb_j;
  Eigen::Matrix<double, 9, 3> J_g;
  const bool want = jacobians != nullptr;
  const Eigen::Matrix<double, 9, 1> r =
      Residual(*p_, T_i, vb_i, T_j, vb_j, g, want ? &J_T_i : nullptr, want ? &J_vb_i : nullptr,
               want ? &J_T_j : nullptr, want ? &J_vb_j : nullptr, want ? &J_g : nullptr);
  Eigen::Map<Eigen::Matrix<double, 9, 1>>{residuals} = sqrt_info_ * r;
  if (!want) return true;
  using Row7 = Eigen::Matrix<double, 9, 7, Eigen::RowMajor>;
  using Row9 = Eigen::Matrix<double, 9, 9, Eigen::RowMajor>;
  using Row3 = Eigen::Matrix<double, 9, 3, Eigen::RowMajor>;
  if (jacobians[0]) Eigen::Map<Row7>{jacobians[0]} = sqrt_info_ * J_T_i * PoseMinusJacobian(T_i);
  if (jacobians[1]) Eigen::Map<Row9>{jacobians[1]} = sqrt_info_ * J_vb_i;
  if (jacobians[2]) Eigen::Map<Row7>{jacobians[2]} = sqrt_info_ * J_T_j * PoseMinusJacobian(T_j);
  if (jacobians[3]) Eigen::Map<Row9>{jacobians[3]} = sqrt_info_ * J_vb_j;
  if (jacobians[4]) Eigen::Map<Row3>{jacobians[4]} = sqrt_info_ * J_g;
  return true;
}

}  // namespace lvicalib
