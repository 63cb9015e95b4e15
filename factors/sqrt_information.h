// The whitening of every factor: sqrt_info with sqrt_info^T sqrt_info =
// covariance^-1, so that |sqrt_info r|^2 is the Mahalanobis distance r^T
// covariance^-1 r. The covariance and the information are both
// Cholesky-factorised and both factorisations are checked: a covariance with
// a non-finite entry, or one that is not positive definite, is reported with
// its smallest eigenvalue instead of silently whitening with garbage.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace lvicalib {

/// Fills *sqrt_info (the upper Cholesky factor of the information) and returns
/// true; or returns false with the reason in *why (which names `what`).
template <int N>
bool SqrtInformation(const Eigen::Matrix<double, N, N>& covariance, const char* what,
                     Eigen::Matrix<double, N, N>* sqrt_info, std::string* why) {
  using Mat = Eigen::Matrix<double, N, N>;
  if (!covariance.allFinite()) {
    *why = std::string(what) + ": the covariance has a non-finite entry";
    return false;
  }
  const Mat sym = 0.5 * (covariance + covariance.transpose());
  const Eigen::LLT<Mat> cov_llt(sym);
  Mat info;
  bool ok = cov_llt.info() == Eigen::Success;
  if (ok) {
    info = cov_llt.solve(Mat::Identity());
    info = (0.5 * (info + info.transpose())).eval();  // eval: the transpose aliases info
    const Eigen::LLT<Mat> info_llt(info);
    ok = info_llt.info() == Eigen::Success && info.allFinite();
    if (ok) *sqrt_info = info_llt.matrixL().transpose();
  }
  if (!ok) {
    const double min_ev = Eigen::SelfAdjointEigenSolver<Mat>(sym, Eigen::EigenvaluesOnly).eigenvalues()(0);
    char buf[160];
    std::snprintf(buf, sizeof(buf), ": the covariance is not positive definite (smallest eigenvalue %.3g)", min_ev);
    *why = what + std::string(buf);
  }
  return ok;
}

}  // namespace lvicalib
