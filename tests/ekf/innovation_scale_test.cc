#include "lvicalib/ekf/innovation_scale.h"

#include <random>

#include <gtest/gtest.h>

#include "lvicalib/ekf/extrinsic_ekf.h"

namespace lvicalib {
namespace {

// Innovations of 6 DoF whose true covariance is alpha R, with S = H P H^T +
// scale R, H P H^T = beta R: the NIS is chi-square(6) (alpha + beta) / (scale + beta).
double Converge(double alpha, double beta, int updates, int seed) {
  std::mt19937 rng(seed);
  std::chi_squared_distribution<double> chi2(6);
  InnovationScale s(6, 30);
  for (int k = 0; k < updates; ++k) s.Add(chi2(rng) * (alpha + beta) / (s.scale() + beta));
  return s.scale();
}

TEST(InnovationScale, FindsTheTrueNoiseScale) {
  for (double alpha : {1.0, 4.0, 25.0}) {
    const double got = Converge(alpha, 0.0, 600, 3);
    std::printf("true scale %.1f: found %.2f\n", alpha, got);
    EXPECT_NEAR(got / alpha, 1.0, 0.3) << alpha;
  }
  // With the state's uncertainty in S as large as R, it still gets there.
  EXPECT_NEAR(Converge(9.0, 1.0, 900, 5) / 9.0, 1.0, 0.3);
}

TEST(InnovationScale, NeverBelowTheSensorsModel) {
  EXPECT_DOUBLE_EQ(Converge(0.2, 0.0, 600, 7), 1.0);
  InnovationScale off(6, 0);
  for (int k = 0; k < 100; ++k) off.Add(100.0);
  EXPECT_DOUBLE_EQ(off.scale(), 1.0);
}

}  // namespace
}  // namespace lvicalib
