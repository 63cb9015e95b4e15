#include "factors/bias_random_walk_factor.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

namespace lvicalib {

BiasRandomWalkFactor::BiasRandomWalkFactor(double dt, double gyro_walk, double accel_walk)
    : w_g_(1.0 / (std::max(gyro_walk, 1e-12) * std::sqrt(std::max(dt, 1e-6)))),
      w_a_(1.0 / (std::max(accel_walk, 1e-12) * std::sqrt(std::max(dt, 1e-6)))) {}

bool BiasRandomWalkFactor::Evaluate(double const* const* x, double* r, double** J) const {
  for (int k = 0; k < 3; ++k) {
    r[k] = w_g_ * (x[1][3 + k] - x[0][3 + k]);
    r[3 + k] = w_a_ * (x[1][6 + k] - x[0][6 + k]);
  }
  if (J == nullptr) return true;
  for (int b = 0; b < 2; ++b) {
    if (J[b] == nullptr) continue;
    Eigen::Map<Eigen::Matrix<double, 6, 9, Eigen::RowMajor>> M(J[b]);
    M.setZero();
    const double s = b == 0 ? -1.0 : 1.0;
    for (int k = 0; k < 3; ++k) {
      M(k, 3 + k) = s * w_g_;
      M(3 + k, 6 + k) = s * w_a_;
    }
  }
  return true;
}

}  // namespace lvicalib
