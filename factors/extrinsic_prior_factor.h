// Prior on an extrinsic from the rig YAML (optional).
//   Residual (6) = diag(1/sigma) Minus(T, T_prior), Minus of lie.h:
//   [Log(R_prior^T R); t - t_prior].
//   Parameter block: T_I_X (7 / 6, PoseManifold).
//   Jacobian (tangent): diag(1/sigma) blockdiag(Jr^-1(Log(R_prior^T R)), I),
//   times PoseMinusJacobian.
//   Noise: sigma = [rotation rad (3); translation m (3)], 1-sigma.
#pragma once

#include <ceres/sized_cost_function.h>

#include "lvicalib/lie.h"

namespace lvicalib {

class ExtrinsicPriorFactor final : public ceres::SizedCostFunction<6, 7> {
 public:
  ExtrinsicPriorFactor(const Pose& prior, const Vec6& sigma);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Pose prior_;
  Vec6 inv_sigma_;
};

}  // namespace lvicalib
