#include "lvicalib/calib/truth_consistency.h"

#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Cholesky>

namespace lvicalib {
namespace {

// e^T P^-1 e over the DoF listed in `index`; infinite if that block is not
// positive definite.
double Nees(const Eigen::VectorXd& e_all, const Mat14& P_all, const std::vector<int>& index) {
  const int n = static_cast<int>(index.size());
  if (n == 0) return 0;
  Eigen::VectorXd e(n);
  Eigen::MatrixXd P(n, n);
  for (int i = 0; i < n; ++i) {
    e(i) = e_all(index[i]);
    for (int j = 0; j < n; ++j) P(i, j) = P_all(index[i], index[j]);
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(P);
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  return e.dot(llt.solve(e));
}

}  // namespace

TruthConsistency ConsistencyOf(const ReportedSolution& s, const GroundTruth& truth) {
  TruthConsistency c;
  Eigen::VectorXd e = Eigen::VectorXd::Zero(kSolutionDof);
  if (s.has_I_C) {
    e.segment<6>(0) = Minus(truth.T_I_C, s.T_I_C);
    e(12) = truth.dt_I_C_s - s.dt_I_C_s;
  }
  if (s.has_I_L) {
    e.segment<6>(6) = Minus(truth.T_I_L, s.T_I_L);
    e(13) = truth.dt_I_L_s - s.dt_I_L_s;
  }
  const Mat14& P = s.covariance_with_offsets;
  std::vector<int> all, extrinsics;
  for (int i = 0; i < kSolutionDof; ++i) {
    const bool of_sensor = i < 6 || i == 12 ? s.has_I_C : s.has_I_L;
    c.estimated[i] = of_sensor && P(i, i) > 0;
    if (!c.estimated[i]) continue;
    c.error[i] = e(i);
    c.normalized_error[i] = e(i) / std::sqrt(P(i, i));
    all.push_back(i);
    if (i < 12) extrinsics.push_back(i);
  }
  c.dof = static_cast<int>(all.size());
  c.dof_extrinsics = static_cast<int>(extrinsics.size());
  c.nees = Nees(e, P, all);
  c.nees_extrinsics = Nees(e, P, extrinsics);
  return c;
}

}  // namespace lvicalib
