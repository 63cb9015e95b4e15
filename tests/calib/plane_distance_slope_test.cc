// FitPlaneDistanceSlope (calib/batch_refinement.h): the planes' distance
// residual against the board's distance. A board scale error k gives a slope
// of k; with none, z is a standard normal deviate, also when the residuals
// are heteroscedastic and correlated in time.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "lvicalib/calib/batch_refinement.h"

namespace lvicalib {
namespace {

// n planes of a rig moving between 1.5 and 4.5 m from the board (a slow
// sweep of the distance, as a hand-held rig's), with a lever-arm offset of
// 40 mm, a scale error k, and noise of sd 2 mm per metre of distance;
// `ar`: the noise's lag-1 autocorrelation (an AR(1) series).
struct Pairs {
  std::vector<double> d, r, w;
};
Pairs Make(int n, double k, double ar, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  Pairs p;
  double u = 0;
  for (int i = 0; i < n; ++i) {
    const double d = 3.0 + 1.5 * std::sin(2 * M_PI * i / (n / 3.0));
    u = ar * u + std::sqrt(1 - ar * ar) * N(rng);
    p.d.push_back(d);
    p.r.push_back(0.040 + k * d + 0.002 * d * u);
    p.w.push_back(1.0);
  }
  return p;
}

TEST(PlaneDistanceSlope, AScaleErrorIsItsSlope) {
  const Pairs p = Make(400, 0.01, 0.0, 1);
  const PlaneDistanceSlope s = FitPlaneDistanceSlope(p.d, p.r, p.w, 50);
  ASSERT_EQ(s.planes, 400);
  EXPECT_NEAR(s.slope, 0.01, 4 * s.standard_error);
  EXPECT_GT(s.z, 30.0);
  EXPECT_NEAR(s.d_min_m, 1.5, 0.01);
  EXPECT_NEAR(s.d_max_m, 4.5, 0.01);
}

// Over 400 draws without a scale error, z has mean 0 and SD 1 within their
// Monte-Carlo errors (0.05 and about 0.04 at 3 sigmas), with white and with
// correlated residuals: without the correlation inflation, AR(1) noise at
// 0.8 gives an SD of z near 3 (sqrt((1 + 0.8) / (1 - 0.8))).
TEST(PlaneDistanceSlope, WithoutAScaleErrorZIsAStandardDeviate) {
  for (const double ar : {0.0, 0.8}) {
    double sum = 0, sum2 = 0;
    const int draws = 400;
    for (int k = 0; k < draws; ++k) {
      const Pairs p = Make(600, 0.0, ar, 100 + k);
      const PlaneDistanceSlope s = FitPlaneDistanceSlope(p.d, p.r, p.w, 50);
      ASSERT_EQ(s.planes, 600);
      sum += s.z;
      sum2 += s.z * s.z;
    }
    const double mean = sum / draws, sd = std::sqrt(sum2 / draws - mean * mean);
    std::printf("AR(1) %.1f: z mean %.3f, SD %.3f over %d draws\n", ar, mean, sd, draws);
    EXPECT_NEAR(mean, 0.0, 0.15) << "AR(1) " << ar;
    EXPECT_GT(sd, 0.8) << "AR(1) " << ar;
    EXPECT_LT(sd, 1.25) << "AR(1) " << ar;
  }
}

TEST(PlaneDistanceSlope, TooFewPairsOrNoSpreadGiveNoFit) {
  Pairs p = Make(9, 0.01, 0.0, 2);
  EXPECT_EQ(FitPlaneDistanceSlope(p.d, p.r, p.w, 50).planes, 0);
  p = Make(50, 0.01, 0.0, 3);
  std::fill(p.d.begin(), p.d.end(), 2.0);
  EXPECT_EQ(FitPlaneDistanceSlope(p.d, p.r, p.w, 50).planes, 0);
  // A weight of zero leaves a pair out of the fit.
  p = Make(50, 0.0, 0.0, 4);
  p.r[10] += 5.0;
  const double without = FitPlaneDistanceSlope(p.d, p.r, p.w, 50).slope;
  p.w[10] = 0.0;
  Pairs q = Make(50, 0.0, 0.0, 4);
  q.w[10] = 0.0;
  EXPECT_NEAR(FitPlaneDistanceSlope(p.d, p.r, p.w, 50).slope, FitPlaneDistanceSlope(q.d, q.r, q.w, 50).slope, 1e-12);
  EXPECT_GT(std::abs(without), 1e-3);
}

}  // namespace
}  // namespace lvicalib
