// How well a reported covariance describes the actual error, when the
// truth is known (a simulated recording's gt.yaml): the normalised
// estimation error squared (NEES) and each DoF's error in its sigmas. Over
// Monte-Carlo runs the NEES of a consistent estimator averages its DoF
// count, and |error| < 3 sigma holds for 99.7 % of them per DoF
// (tools/consistency.sh runs such a study).
#pragma once

#include <array>

#include "lvicalib/calib/calibration_report.h"
#include "lvicalib/config/ground_truth.h"

namespace lvicalib {

/// The DoF in the order of ReportedSolution::covariance_with_offsets:
/// [dT_I_C (rotation rad, translation m); dT_I_L; d dt_I_C; d dt_I_L (s)].
inline constexpr int kSolutionDof = 14;

struct TruthConsistency {
  /// error = truth - estimate in the solution's tangent: Minus(T_true,
  /// T_est) (lie.h; the covariance is that of the right perturbation) and
  /// dt_true - dt_est. Zero on a DoF the solution does not estimate.
  std::array<double, kSolutionDof> error{};
  /// error / sigma per DoF; 0 where not estimated.
  std::array<double, kSolutionDof> normalized_error{};
  /// Which DoF the solution estimates: those of its sensors with a positive
  /// variance (an offset held fixed has none).
  std::array<bool, kSolutionDof> estimated{};
  /// e^T P^-1 e over the estimated DoF, and over its extrinsic DoF only
  /// (the 6 or 12 of T_I_C and T_I_L). Infinite if that block of P is not
  /// positive definite.
  double nees = 0, nees_extrinsics = 0;
  int dof = 0, dof_extrinsics = 0;
};

TruthConsistency ConsistencyOf(const ReportedSolution& solution, const GroundTruth& truth);

}  // namespace lvicalib
