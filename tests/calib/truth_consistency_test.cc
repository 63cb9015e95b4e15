// NEES against the truth (calib/truth_consistency.h): the error convention of
// the right perturbation, the DoF a mode estimates, and the property that
// matters: with errors drawn from the reported covariance, the NEES
// averages the DoF count.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "lvicalib/calib/truth_consistency.h"

namespace lvicalib {
namespace {

Mat14 RandomCovariance(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Mat14 A;
  for (int i = 0; i < 14; ++i)
    for (int j = 0; j < 14; ++j) A(i, j) = n(*rng);
  // Rotations ~1e-3 rad, translations ~1e-3 m, offsets ~1e-4 s, correlated.
  Eigen::Matrix<double, 14, 1> s = Eigen::Matrix<double, 14, 1>::Constant(1e-3);
  s(12) = s(13) = 1e-4;
  return s.asDiagonal() * (A * A.transpose() / 14.0 + Mat14::Identity()) * s.asDiagonal();
}

struct Draw {
  ReportedSolution estimate;
  GroundTruth truth;
  Eigen::Matrix<double, 14, 1> delta;
};

// The truth at the estimate moved by delta ~ N(0, P) in the solution's tangent.
Draw MakeDraw(const Mat14& P, std::mt19937* rng, bool camera = true, bool lidar = true) {
  std::normal_distribution<double> n(0.0, 1.0);
  Draw d;
  d.estimate.has_I_C = camera;
  d.estimate.has_I_L = lidar;
  d.estimate.T_I_C = Pose(ExpQuat<double>(Vec3(0.3, -1.2, 2.0)), Vec3(0.1, -0.05, 0.2));
  d.estimate.T_I_L = Pose(ExpQuat<double>(Vec3(-2.1, 0.4, 0.7)), Vec3(-0.2, 0.3, 0.05));
  d.estimate.dt_I_C_s = -0.025;
  d.estimate.dt_I_L_s = 0.008;
  d.estimate.covariance_with_offsets = P;
  d.estimate.covariance = P.topLeftCorner<12, 12>();
  Eigen::Matrix<double, 14, 1> z;
  for (int i = 0; i < 14; ++i) z(i) = n(*rng);
  const Eigen::LLT<Mat14> llt(P);
  d.delta = llt.matrixL() * z;
  d.truth.T_I_C = Plus(d.estimate.T_I_C, Vec6(d.delta.segment<6>(0)));
  d.truth.T_I_L = Plus(d.estimate.T_I_L, Vec6(d.delta.segment<6>(6)));
  d.truth.dt_I_C_s = d.estimate.dt_I_C_s + d.delta(12);
  d.truth.dt_I_L_s = d.estimate.dt_I_L_s + d.delta(13);
  return d;
}

TEST(TruthConsistency, ErrorIsTheRightPerturbationAndNeesItsQuadraticForm) {
  std::mt19937 rng(3);
  const Mat14 P = RandomCovariance(&rng);
  const Draw d = MakeDraw(P, &rng);
  const TruthConsistency c = ConsistencyOf(d.estimate, d.truth);
  ASSERT_EQ(c.dof, 14);
  ASSERT_EQ(c.dof_extrinsics, 12);
  for (int i = 0; i < 14; ++i) {
    EXPECT_NEAR(c.error[i], d.delta(i), 1e-12) << i;
    EXPECT_NEAR(c.normalized_error[i], d.delta(i) / std::sqrt(P(i, i)), 1e-8) << i;
  }
  EXPECT_NEAR(c.nees, d.delta.dot(P.ldlt().solve(d.delta)), 1e-8 * c.nees);
  const Eigen::Matrix<double, 12, 1> e12 = d.delta.head<12>();
  const Eigen::Matrix<double, 12, 12> P12 = P.topLeftCorner<12, 12>();
  EXPECT_NEAR(c.nees_extrinsics, e12.dot(P12.ldlt().solve(e12)), 1e-8 * c.nees_extrinsics);
}

TEST(TruthConsistency, NeesAveragesTheDofWhenTheCovarianceIsRight) {
  std::mt19937 rng(11);
  const Mat14 P = RandomCovariance(&rng);
  double sum = 0, sum_camera = 0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    const Draw d = MakeDraw(P, &rng);
    sum += ConsistencyOf(d.estimate, d.truth).nees;
    const Draw c = MakeDraw(P, &rng, true, false);
    sum_camera += ConsistencyOf(c.estimate, c.truth).nees;
  }
  // The mean of n chi-square(k) draws: k with a 1-sigma of sqrt(2 k / n).
  EXPECT_NEAR(sum / n, 14.0, 4 * std::sqrt(2.0 * 14 / n));
  // The camera-IMU mode: T_I_C and dt_I_C only, whatever P holds elsewhere
  // (its 7x7 block is the marginal of the same Gaussian).
  EXPECT_NEAR(sum_camera / n, 7.0, 4 * std::sqrt(2.0 * 7 / n));
  // A covariance twice too large halves it.
  double conservative = 0;
  for (int k = 0; k < n; ++k) {
    Draw d = MakeDraw(P, &rng);
    d.estimate.covariance_with_offsets *= 2.0;
    conservative += ConsistencyOf(d.estimate, d.truth).nees;
  }
  EXPECT_NEAR(conservative / n, 7.0, 4 * std::sqrt(2.0 * 14 / n) / 2);
}

TEST(TruthConsistency, ModesAndFixedOffsetsCountOnlyWhatIsEstimated) {
  std::mt19937 rng(5);
  Mat14 P = RandomCovariance(&rng);
  const Draw lidar = MakeDraw(P, &rng, false, true);
  const TruthConsistency l = ConsistencyOf(lidar.estimate, lidar.truth);
  EXPECT_EQ(l.dof, 7);
  EXPECT_EQ(l.dof_extrinsics, 6);
  for (int i : {0, 1, 2, 3, 4, 5, 12}) {
    EXPECT_FALSE(l.estimated[i]);
    EXPECT_EQ(l.normalized_error[i], 0.0);
  }
  EXPECT_TRUE(l.estimated[13]);
  // An offset held fixed has no variance: it is left out.
  P.row(12).setZero();
  P.col(12).setZero();
  const Draw fixed = MakeDraw(RandomCovariance(&rng), &rng);
  Draw f = fixed;
  f.estimate.covariance_with_offsets = P;
  const TruthConsistency c = ConsistencyOf(f.estimate, f.truth);
  EXPECT_EQ(c.dof, 13);
  EXPECT_FALSE(c.estimated[12]);
  EXPECT_TRUE(std::isfinite(c.nees));
}

TEST(TruthConsistency, ACovarianceThatIsNotPositiveDefiniteGivesInfinity) {
  std::mt19937 rng(9);
  Draw d = MakeDraw(RandomCovariance(&rng), &rng);
  d.estimate.covariance_with_offsets(0, 1) = d.estimate.covariance_with_offsets(1, 0) =
      10 * std::sqrt(d.estimate.covariance_with_offsets(0, 0) * d.estimate.covariance_with_offsets(1, 1));
  const TruthConsistency c = ConsistencyOf(d.estimate, d.truth);
  EXPECT_TRUE(std::isinf(c.nees));
  EXPECT_TRUE(std::isinf(c.nees_extrinsics));
}

}  // namespace
}  // namespace lvicalib
