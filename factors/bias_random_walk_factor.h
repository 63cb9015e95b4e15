// Bias random walk between nodes i and j over dt seconds.
//   Parameter blocks: vb_i, vb_j = [v_W, b_g, b_a] (9 each, Euclidean).
//   Residual (6) = [ (b_gj - b_gi) / (s_gw sqrt(dt)) ; (b_aj - b_ai) / (s_aw sqrt(dt)) ]
//   Jacobians: d r / d vb_i = -[0 | diag(1/s) ], d r / d vb_j = +[0 | diag(1/s)]
//   (zero on the velocity columns).
//   Noise: Kalibr's gyroscope_random_walk s_gw (rad/s^2/sqrt(Hz)) and
//   accelerometer_random_walk s_aw (m/s^3/sqrt(Hz)), continuous time.
#pragma once

#include <ceres/sized_cost_function.h>

namespace lvicalib {

class BiasRandomWalkFactor final : public ceres::SizedCostFunction<6, 9, 9> {
 public:
  BiasRandomWalkFactor(double dt_s, double gyro_walk, double accel_walk);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double w_g_, w_a_;  // 1 / (s sqrt(dt))
};

}  // namespace lvicalib
