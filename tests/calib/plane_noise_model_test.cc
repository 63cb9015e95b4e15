// LidarPlaneNoise (calib/measurement_models.h) against Monte Carlo: the
// default (independent) model must give each of [n_L, d_L]'s parts its own
// variance, for an elongated board seen off its normal, where the board's
// short side sets one tilt and the tilt sets the distance at the LiDAR.
#include <random>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "lvicalib/calib/measurement_models.h"
#include "lvicalib/frontend/board_plane.h"

namespace lvicalib {
namespace {

TEST(LidarPlaneNoise, TheIndependentModelHasTheMonteCarloMarginals) {
  // A 1.0 x 0.4 m board 3 m away, 45 degrees off the line of sight, 6 rings
  // across its short side, 3 cm range noise along each beam.
  const Mat3 R_L_B = ExpSO3(Vec3(0, 45 * M_PI / 180, 0)) * ExpSO3(Vec3(0, M_PI / 2, 0));
  const Vec3 centre(3.0, 0.8, 0.1);
  std::vector<Vec3> clean;
  for (int ring = 0; ring < 6; ++ring)
    for (int i = 0; i < 50; ++i) clean.push_back(centre + R_L_B * Vec3(-0.5 + i / 49.0, -0.2 + 0.4 * ring / 5.0, 0));
  Vec3 n_true;
  double d_true, rms;
  FitPlane(clean, &n_true, &d_true, &rms);
  // The board's in-plane axes in L: along its long (x) and short (y) side.
  const Vec3 u_long = R_L_B.col(0), u_short = R_L_B.col(1);

  MeasurementModelOptions o;
  o.plane_noise_model = MeasurementModelOptions::PlaneNoiseModel::kIndependent;
  o.lidar_plane_angle_deg = 0;  // no floors: the statistics alone
  o.lidar_plane_distance_m = 0;
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0, 0.03);
  const int trials = 3000;
  double emp_long = 0, emp_short = 0, emp_d = 0, mod_long = 0, mod_short = 0, mod_d = 0, cross = 0;
  for (int t = 0; t < trials; ++t) {
    std::vector<Vec3> pts = clean;
    for (auto& p : pts) p += g(rng) * p.normalized();
    const RangeNoisePlaneFit fit = FitPlaneWithRangeNoise(pts);
    LidarBoardPlane plane;
    plane.n_L = fit.n;
    plane.d_L = fit.d;
    plane.inliers = pts;
    plane.rms_m = fit.rms_m;
    plane.centroid_L = fit.centroid;
    plane.covariance = fit.covariance;
    const PlaneCovariance P = LidarPlaneNoise(plane, o);
    const Vec3 dn = fit.n - n_true;
    emp_long += std::pow(dn.dot(u_long), 2) / trials;
    emp_short += std::pow(dn.dot(u_short), 2) / trials;
    emp_d += std::pow(fit.d - d_true, 2) / trials;
    mod_long += u_long.dot(P.topLeftCorner<3, 3>() * u_long) / trials;
    mod_short += u_short.dot(P.topLeftCorner<3, 3>() * u_short) / trials;
    mod_d += P(3, 3) / trials;
    cross += P.block<3, 1>(0, 3).norm() / trials;
  }
  std::printf("independent model / Monte Carlo: tilt along the long side %.3f, along the short side %.3f, "
              "distance %.3f; sigmas MC %.3f / %.3f deg, %.2f mm\n",
              mod_long / emp_long, mod_short / emp_short, mod_d / emp_d, std::sqrt(emp_long) * 180 / M_PI,
              std::sqrt(emp_short) * 180 / M_PI, 1e3 * std::sqrt(emp_d));
  // The short side's tilt is the larger (the points span less of it).
  EXPECT_GT(emp_short, 2.0 * emp_long);
  EXPECT_NEAR(mod_long / emp_long, 1.0, 0.15);
  EXPECT_NEAR(mod_short / emp_short, 1.0, 0.15);
  // d at the LiDAR carries the tilt about the points' centroid, metres away.
  EXPECT_NEAR(mod_d / emp_d, 1.0, 0.15);
  EXPECT_EQ(cross, 0.0);  // independent: no tilt-distance term
}

TEST(LidarPlaneNoise, TheFloorsHoldWhereTheStatisticsAreSmaller) {
  LidarBoardPlane plane;
  plane.n_L = Vec3(-1, 0, 0);
  plane.d_L = 3;
  plane.centroid_L = Vec3(3, 0, 0);
  plane.covariance = PlaneCovarianceAboutPoint(plane.centroid_L, 1e-10 * (Mat3() << 0, 0, 0, 0, 1, 0, 0, 0, 1).finished(),
                                               1e-10);
  plane.inliers.assign(100, Vec3(3, 0, 0));
  MeasurementModelOptions o;
  const PlaneCovariance P = LidarPlaneNoise(plane, o);
  const double floor_rad = o.lidar_plane_angle_deg * M_PI / 180;
  EXPECT_NEAR(P(1, 1), floor_rad * floor_rad, 1e-12);
  EXPECT_NEAR(P(2, 2), floor_rad * floor_rad, 1e-12);
  EXPECT_NEAR(P(0, 0), 0.0, 1e-12);  // nothing along the normal itself
  EXPECT_NEAR(P(3, 3), o.lidar_plane_distance_m * o.lidar_plane_distance_m, 1e-12);
}

}  // namespace
}  // namespace lvicalib
