// The project's quaternion manifold for Ceres (DESIGN.md section 2): Eigen
// storage (x, y, z, w), Hamilton product, RIGHT perturbation with a FULL-angle
// rotation vector, so that Ceres' tangent space is the one of lie.h:
//   Plus(q, d)  = q * Exp(d)
//   Minus(y, x) = Log(x^-1 * y)
// (Ceres' QuaternionManifold and EigenQuaternionManifold perturb on the left
// with a half angle: a covariance read from them is in another frame and 4x
// too small in rad^2.)
//
// Jacobians at the origin of the tangent, with q = (v, w) in (x, y, z, w):
//   PlusJacobian(q)  = d(q * Exp(d))/dd |d=0     = 1/2 [ w I + [v]x ; -v^T ]   (4x3)
//   MinusJacobian(q) = d Log(q^-1 y)/dy |y=q     = 2 [ w I - [v]x , -v ]      (3x4)
// and MinusJacobian * PlusJacobian = I.
//
// A pose block is [qx, qy, qz, qw, tx, ty, tz] on PoseManifold =
// ProductManifold<RightQuaternionManifold, EuclideanManifold<3>>: tangent
// [dtheta; dt], lie.h's Plus/Minus on SO(3) x R^3.
#pragma once

#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

#include <Eigen/Core>

#include "lvicalib/lie.h"

namespace lvicalib {

class RightQuaternionManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 3; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const Eigen::Map<const Quat> q(x);
    const Eigen::Map<const Vec3> d(delta);
    Eigen::Map<Quat>{x_plus_delta} = (q * ExpQuat<double>(Vec3(d))).normalized();
    return true;
  }
  bool PlusJacobian(const double* x, double* jacobian) const override {
    const Eigen::Map<const Quat> q(x);
    Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> J(jacobian);
    J.topRows<3>() = 0.5 * (q.w() * Mat3::Identity() + Skew(Vec3(q.vec())));
    J.row(3) = -0.5 * q.vec().transpose();
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    const Eigen::Map<const Quat> qy(y), qx(x);
    Eigen::Map<Vec3>{y_minus_x} = LogQuat<double>(qx.conjugate() * qy);
    return true;
  }
  bool MinusJacobian(const double* x, double* jacobian) const override {
    const Eigen::Map<const Quat> q(x);
    Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> J(jacobian);
    J.leftCols<3>() = 2.0 * (q.w() * Mat3::Identity() - Skew(Vec3(q.vec())));
    J.col(3) = -2.0 * q.vec();
    return true;
  }
};

using PoseManifold = ceres::ProductManifold<RightQuaternionManifold, ceres::EuclideanManifold<3>>;

/// Ambient layout of a pose block.
inline constexpr int kPoseSize = 7;
inline Pose PoseFromBlock(const double* b) {
  return Pose(Eigen::Map<const Quat>(b), Eigen::Map<const Vec3>(b + 4));
}
inline void PoseToBlock(const Pose& T, double* b) {
  Eigen::Map<Quat>{b} = T.q;
  Eigen::Map<Vec3>{b + 4} = T.t;
}

/// d(tangent)/d(ambient) of a pose block at T: blockdiag(MinusJacobian(q), I).
/// A factor with tangent Jacobian J_t (rows x 6) hands Ceres J_t * this.
inline Eigen::Matrix<double, 6, 7> PoseMinusJacobian(const Pose& T) {
  Eigen::Matrix<double, 6, 7> M = Eigen::Matrix<double, 6, 7>::Zero();
  M.block<3, 3>(0, 0) = 2.0 * (T.q.w() * Mat3::Identity() - Skew(Vec3(T.q.vec())));
  M.block<3, 1>(0, 3) = -2.0 * T.q.vec();
  M.block<3, 3>(3, 4) = Mat3::Identity();
  return M;
}

}  // namespace lvicalib
