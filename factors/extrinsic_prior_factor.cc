#include "factors/extrinsic_prior_factor.h"

#include "factors/right_quaternion_manifold.h"

namespace lvicalib {

ExtrinsicPriorFactor::ExtrinsicPriorFactor(const Pose& prior, const Vec6& sigma)
    : prior_(prior), inv_sigma_(sigma.cwiseInverse()) {}

bool ExtrinsicPriorFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  const Pose T = PoseFromBlock(x[0]);
  const Vec6 r = Minus(T, prior_);
  Eigen::Map<Vec6>{residuals} = inv_sigma_.asDiagonal() * r;
  if (jacobians == nullptr || jacobians[0] == nullptr) return true;
  Mat6 J = Mat6::Identity();
  J.topLeftCorner<3, 3>() = RightJacobianInverseSO3(r.head<3>());
  Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>>{jacobians[0]} =
      inv_sigma_.asDiagonal() * J * PoseMinusJacobian(T);
  return true;
}

}  // namespace lvicalib
