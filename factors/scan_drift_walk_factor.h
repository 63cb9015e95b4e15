// The random walk of the scan-to-map odometry's drift between two matched
// sweeps (residuals/lidar_imu_pose.h, "The drift as a state";
// BatchOptions::scan_pose_drift).
//   Parameter blocks: d_a, d_k (6 each, Euclidean, in the tangent of the
//   scan-pose residual [rotation; translation]); d_a null: the first
//   matched sweep, whose drift is 0 by construction (it is the map's
//   origin), so the block is d_k alone.
//   Residual (6) = S (d_k - d_a), S^T S = Q^-1, Q the drift's growth
//   between the two sweeps (6x6).
//   Jacobians: d / d d_a = -S, d / d d_k = S.
#pragma once

#include <string>

#include <ceres/cost_function.h>

#include "lvicalib/lie.h"

namespace lvicalib {

class ScanDriftWalkFactor final : public ceres::CostFunction {
 public:
  /// `from_origin`: the walk starts at the first sweep (one block, d_k).
  ScanDriftWalkFactor(const Mat6& growth_covariance, bool from_origin);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  bool ok() const { return ok_; }
  const std::string& failure() const { return failure_; }

 private:
  bool ok_ = false, from_origin_ = false;
  std::string failure_;
  Mat6 sqrt_info_;
};

}  // namespace lvicalib
