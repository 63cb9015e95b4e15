// The board planes' noise models (residuals/camera_lidar_plane.h) against
// Monte Carlo: the LiDAR's plane fit and the camera's board plane, each for a
// board seen off its normal, where the tilt-distance correlation matters.
#include <random>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "lvicalib/frontend/board_plane.h"
#include "lvicalib/frontend/board_pose.h"

namespace lvicalib {
namespace {

// Empirical covariance of [n, d] errors and its ratio to the model along the
// distance and the two tilt directions.
struct Comparison {
  double var_d_ratio = 0, tilt_ratio[2] = {0, 0}, corr_model = 0, corr_empirical = 0, nees = 0;
};

Comparison Compare(const std::vector<Eigen::Vector4d>& errors, const PlaneCovariance& model, const Vec3& n) {
  Eigen::Matrix4d E = Eigen::Matrix4d::Zero();
  for (const auto& e : errors) E += e * e.transpose();
  E /= errors.size();
  // A tangent basis of n, and the 3-dim [tilt_1, tilt_2, d] coordinates.
  const Vec3 a = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 u1 = n.cross(a).normalized(), u2 = n.cross(u1);
  Eigen::Matrix<double, 3, 4> B = Eigen::Matrix<double, 3, 4>::Zero();
  B.block<1, 3>(0, 0) = u1.transpose();
  B.block<1, 3>(1, 0) = u2.transpose();
  B(2, 3) = 1;
  const Mat3 M = B * model * B.transpose(), Em = B * E * B.transpose();
  Comparison c;
  c.var_d_ratio = Em(2, 2) / M(2, 2);
  c.tilt_ratio[0] = Em(0, 0) / M(0, 0);
  c.tilt_ratio[1] = Em(1, 1) / M(1, 1);
  // The largest tilt-distance correlation of the model, and the same entry's empirical value.
  const int k = std::abs(M(0, 2)) / std::sqrt(M(0, 0)) > std::abs(M(1, 2)) / std::sqrt(M(1, 1)) ? 0 : 1;
  c.corr_model = M(k, 2) / std::sqrt(M(k, k) * M(2, 2));
  c.corr_empirical = Em(k, 2) / std::sqrt(Em(k, k) * Em(2, 2));
  const Eigen::LDLT<Mat3> ldlt(M);
  for (const auto& e : errors) c.nees += (B * e).dot(ldlt.solve(B * e));
  c.nees /= errors.size();
  return c;
}

// Prints the comparison and checks the model against it: variances within
// `tolerance` (relative), the correlation within 0.05, the NEES within 0.3 of 3.
void ExpectConsistent(const char* what, const Comparison& c, double tolerance) {
  std::printf("%s: var(d) ratio %.3f, tilt ratios %.3f %.3f, correlation model %.3f empirical %.3f, NEES %.3f of 3\n",
              what, c.var_d_ratio, c.tilt_ratio[0], c.tilt_ratio[1], c.corr_model, c.corr_empirical, c.nees);
  EXPECT_NEAR(c.var_d_ratio, 1.0, tolerance) << what;
  EXPECT_NEAR(c.tilt_ratio[0], 1.0, tolerance) << what;
  EXPECT_NEAR(c.tilt_ratio[1], 1.0, tolerance) << what;
  EXPECT_NEAR(c.corr_empirical, c.corr_model, 0.05) << what;
  EXPECT_NEAR(c.nees, 3.0, 0.3) << what;
}

TEST(PlaneCovariance, LidarFitMatchesMonteCarloForAnObliqueBoard) {
  // A 0.9 x 1.2 m board 3 m away, 40 degrees off the LiDAR's line of sight,
  // sampled by 8 rings, range noise 3 cm along each beam (a VLP-16's datasheet figure).
  const Mat3 R_L_B = ExpSO3(Vec3(0, 40 * M_PI / 180, 0)) * ExpSO3(Vec3(0, M_PI / 2, 0));
  const Vec3 centre(3.0, 1.2, 0.2);
  std::vector<Vec3> clean;
  for (int ring = 0; ring < 8; ++ring)
    for (int i = 0; i < 40; ++i) clean.push_back(centre + R_L_B * Vec3(-0.45 + 0.9 * i / 39.0, -0.6 + 1.2 * ring / 7.0, 0));
  Vec3 n_true;
  double d_true, rms;
  FitPlane(clean, &n_true, &d_true, &rms);
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 0.03);
  std::vector<Eigen::Vector4d> errors, plain;
  PlaneCovariance mean_model = PlaneCovariance::Zero();
  double mean_sigma_r = 0;
  const int trials = 4000;
  for (int t = 0; t < trials; ++t) {
    std::vector<Vec3> pts = clean;
    for (auto& p : pts) p += g(rng) * p.normalized();
    Vec3 n;
    double d;
    FitPlane(pts, &n, &d, &rms);
    plain.push_back((Eigen::Vector4d() << n - n_true, d - d_true).finished());
    const RangeNoisePlaneFit fit = FitPlaneWithRangeNoise(pts);
    errors.push_back((Eigen::Vector4d() << fit.n - n_true, fit.d - d_true).finished());
    mean_model += fit.covariance / trials;
    mean_sigma_r += fit.range_sigma_m / trials;
  }
  // The plain fit's tilt bias, in units of the fit's own 1-sigma, and the corrected fit's.
  Eigen::Vector4d bias_plain = Eigen::Vector4d::Zero(), bias = Eigen::Vector4d::Zero();
  for (int t = 0; t < trials; ++t) {
    bias_plain += plain[t] / trials;
    bias += errors[t] / trials;
  }
  const double sigma_d = std::sqrt(mean_model(3, 3));
  std::printf("LiDAR fit: sigma_r %.4f m measured (0.03 true); d bias plain %.2f sigma, corrected %.3f sigma; "
              "normal bias plain %.3f deg, corrected %.4f deg\n",
              mean_sigma_r, bias_plain(3) / sigma_d, bias(3) / sigma_d, bias_plain.head<3>().norm() * 180 / M_PI,
              bias.head<3>().norm() * 180 / M_PI);
  EXPECT_NEAR(mean_sigma_r, 0.03, 0.001);
  EXPECT_GT(std::abs(bias_plain(3)), 0.5 * sigma_d);  // the bias the correction is for
  EXPECT_LT(std::abs(bias(3)), 0.1 * sigma_d);
  const Comparison c = Compare(errors, mean_model, n_true);
  ExpectConsistent("LiDAR fit (corrected)", c, 0.1);
  EXPECT_GT(std::abs(c.corr_model), 0.5);  // the oblique board's d is mostly its tilt
  // Without the correlation (n and d independent) the distance's variance
  // would be the centroid's alone, many times too small.
  EXPECT_GT(mean_model(3, 3), 10 * (0.03 * 0.03 / clean.size()));
  // A board seen face-on: nothing to correct, the same fit as FitPlane.
  std::vector<Vec3> face;
  for (int ring = 0; ring < 8; ++ring)
    for (int i = 0; i < 40; ++i) face.push_back(Vec3(3.0, -0.45 + 0.9 * i / 39.0, -0.6 + 1.2 * ring / 7.0));
  for (auto& p : face) p += g(rng) * p.normalized();
  Vec3 n_plain;
  double d_plain;
  FitPlane(face, &n_plain, &d_plain, &rms);
  const RangeNoisePlaneFit face_fit = FitPlaneWithRangeNoise(face);
  EXPECT_LT((face_fit.n - n_plain).norm(), 0.2 * std::sqrt(face_fit.covariance.topLeftCorner(3, 3).trace()));
}

TEST(PlaneCovariance, CameraBoardPlaneMatchesMonteCarlo) {
  const CameraModel cam(PinholeIntrinsics{700, 700, 640.5, 480.5, DistortionModel::kRadTan, {-0.1, 0.05, 0, 0}, 1280, 960});
  std::vector<Vec3> X;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 9; ++c) X.emplace_back(0.1 * c, 0.1 * r, 0.0);
  const Pose truth(ExpQuat<double>(Vec3(0.2, 0.6, 0.1)), Vec3(-0.9, -0.3, 3.0));
  Vec3 n_true;
  double d_true;
  BoardPlaneInCamera(truth, &n_true, &d_true);
  std::vector<Eigen::Vector2d> z(X.size());
  for (size_t i = 0; i < X.size(); ++i) ASSERT_TRUE(cam.Project(truth * X[i], &z[i]));
  std::mt19937 rng(9);
  std::normal_distribution<double> g(0, 0.5);
  std::vector<Eigen::Vector4d> errors;
  PlaneCovariance mean_model = PlaneCovariance::Zero();
  const int trials = 2000;
  for (int t = 0; t < trials; ++t) {
    std::vector<Eigen::Vector2d> zn = z;
    for (auto& p : zn) p += Eigen::Vector2d(g(rng), g(rng));
    auto est = SolveBoardPose(cam, X, zn);
    ASSERT_TRUE(est.ok());
    Vec3 n;
    double d;
    BoardPlaneInCamera(est->T_C_B, &n, &d);
    errors.push_back((Eigen::Vector4d() << n - n_true, d - d_true).finished());
    mean_model += BoardPlaneCovarianceInCamera(est->T_C_B, est->covariance) / trials;
  }
  ExpectConsistent("camera plane", Compare(errors, mean_model, n_true), 0.15);
}

TEST(PlaneCovariance, AboutTheFootOfThePerpendicularTiltAndDistanceAreIndependent) {
  const Vec3 n = Vec3(1, 2, -2).normalized();
  const PlaneCovariance P = IsotropicPlaneCovariance(n, -2.5 * n, 0.01, 0.003);
  EXPECT_NEAR(P(3, 3), 0.003 * 0.003, 1e-15);
  EXPECT_LT((P.block<3, 1>(0, 3)).norm(), 1e-15);
  EXPECT_LT((P.topLeftCorner(3, 3) * n).norm(), 1e-15);  // tilt in the tangent plane
  // 2 m off the foot, a 0.01 rad tilt moves d by 2 cm.
  const Vec3 off = n.cross(Vec3::UnitX()).normalized();
  const PlaneCovariance Q = IsotropicPlaneCovariance(n, -2.5 * n + 2.0 * off, 0.01, 0.0);
  EXPECT_NEAR(std::sqrt(Q(3, 3)), 0.02, 1e-12);
}

}  // namespace
}  // namespace lvicalib
