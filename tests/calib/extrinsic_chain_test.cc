// The daisy chain T_C_L = T_I_C^-1 T_I_L: its Jacobian against numeric
// differentiation, and its covariance against Monte Carlo.
#include <random>

#include <gtest/gtest.h>

#include "lvicalib/calib/extrinsic_chain.h"

namespace lvicalib {
namespace {

Pose RandomPose(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Pose(ExpQuat<double>(Vec3(n(*rng), n(*rng), n(*rng))), Vec3(n(*rng), n(*rng), n(*rng)) * 0.2);
}

TEST(ExtrinsicChain, JacobianMatchesNumericDifferentiation) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 100; ++trial) {
    const Pose T_I_C = RandomPose(&rng), T_I_L = RandomPose(&rng);
    const ChainedExtrinsic c = ChainCameraLidar(T_I_C, T_I_L, Mat12::Identity());
    Eigen::Matrix<double, 6, 12> numeric;
    const double h = 1e-6;
    for (int i = 0; i < 12; ++i) {
      Vec6 d = Vec6::Zero();
      d(i % 6) = h;
      const Pose C = i < 6 ? Plus(T_I_C, d) : T_I_C;
      const Pose L = i < 6 ? T_I_L : Plus(T_I_L, d);
      Vec6 d2 = Vec6::Zero();
      d2(i % 6) = -h;
      const Pose Cm = i < 6 ? Plus(T_I_C, d2) : T_I_C;
      const Pose Lm = i < 6 ? T_I_L : Plus(T_I_L, d2);
      numeric.col(i) = (Minus(C.Inverse() * L, c.T_C_L) - Minus(Cm.Inverse() * Lm, c.T_C_L)) / (2 * h);
    }
    ASSERT_LT((numeric - c.jacobian).cwiseAbs().maxCoeff(), 1e-6) << "trial " << trial << "\n"
                                                                  << numeric << "\n\n" << c.jacobian;
  }
}

TEST(ExtrinsicChain, CovarianceMatchesMonteCarlo) {
  std::mt19937 rng(3);
  const Pose T_I_C = RandomPose(&rng), T_I_L = RandomPose(&rng);
  Mat12 P = Mat12::Zero();
  Vec6 s;
  s << 0.002, 0.003, 0.001, 0.004, 0.002, 0.003;
  P.block<6, 6>(0, 0) = s.cwiseAbs2().asDiagonal();
  P.block<6, 6>(6, 6) = (0.5 * s).cwiseAbs2().asDiagonal();
  P(2, 9) = P(9, 2) = 0.5 * 0.001 * 0.002;  // a correlation across the two
  const ChainedExtrinsic c = ChainCameraLidar(T_I_C, T_I_L, P);
  const Eigen::LLT<Mat12> llt(P);
  std::normal_distribution<double> n(0.0, 1.0);
  Mat6 sample = Mat6::Zero();
  const int kRuns = 20000;
  for (int k = 0; k < kRuns; ++k) {
    Eigen::Matrix<double, 12, 1> z;
    for (int i = 0; i < 12; ++i) z(i) = n(rng);
    const Eigen::Matrix<double, 12, 1> d = llt.matrixL() * z;
    const Vec6 e = Minus(Plus(T_I_C, d.head<6>()).Inverse() * Plus(T_I_L, d.tail<6>()), c.T_C_L);
    sample += e * e.transpose() / kRuns;
  }
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(std::sqrt(sample(i, i)), std::sqrt(c.covariance(i, i)), 0.03 * std::sqrt(c.covariance(i, i)));
  }
}

}  // namespace
}  // namespace lvicalib
