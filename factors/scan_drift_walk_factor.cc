#include "factors/scan_drift_walk_factor.h"

#include <Eigen/Dense>

#include "factors/sqrt_information.h"

namespace lvicalib {

ScanDriftWalkFactor::ScanDriftWalkFactor(const Mat6& growth_covariance, bool from_origin) : from_origin_(from_origin) {
  ok_ = SqrtInformation<6>(growth_covariance, "scan drift walk", &sqrt_info_, &failure_);
  set_num_residuals(6);
  mutable_parameter_block_sizes()->assign(from_origin ? 1 : 2, 6);
}

bool ScanDriftWalkFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  using RowMat6 = Eigen::Matrix<double, 6, 6, Eigen::RowMajor>;
  const Eigen::Map<const Vec6> d_k(x[from_origin_ ? 0 : 1]);
  const Vec6 step = from_origin_ ? Vec6(d_k) : Vec6(d_k - Eigen::Map<const Vec6>(x[0]));
  Eigen::Map<Vec6>{residuals} = sqrt_info_ * step;
  if (jacobians == nullptr) return true;
  if (from_origin_) {
    if (jacobians[0]) Eigen::Map<RowMat6>{jacobians[0]} = sqrt_info_;
    return true;
  }
  if (jacobians[0]) Eigen::Map<RowMat6>{jacobians[0]} = -sqrt_info_;
  if (jacobians[1]) Eigen::Map<RowMat6>{jacobians[1]} = sqrt_info_;
  return true;
}

}  // namespace lvicalib
