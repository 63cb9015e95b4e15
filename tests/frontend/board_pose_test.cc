#include "lvicalib/frontend/board_pose.h"

#include <random>

#include <gtest/gtest.h>

namespace lvicalib {
namespace {

TEST(BoardPose, RecoversThePoseExactlyWithoutNoiseForEveryLens) {
  std::vector<PinholeIntrinsics> lenses = {
      {1100, 1100, 800.5, 600.3, DistortionModel::kRadTan, {-0.12, 0.08, 2e-4, -1e-4}, 1600, 1200},
      {460, 460, 320.4, 240.2, DistortionModel::kEquidistant, {0.1, 0.01, -0.002, 0.0005}, 640, 480}};
  std::vector<Vec3> X;
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 11; ++c) X.emplace_back(0.08 * c, 0.08 * r, 0.0);
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 1);
  for (const auto& k : lenses) {
    const CameraModel cam(k);
    for (int trial = 0; trial < 20; ++trial) {
      const Pose truth(ExpQuat<double>(Vec3(0.4 * n(rng), 0.4 * n(rng), 0.4 * n(rng))),
                       Vec3(-0.4 + 0.1 * n(rng), -0.3 + 0.1 * n(rng), 2.5 + 0.3 * n(rng)));
      std::vector<Eigen::Vector2d> z(X.size());
      for (size_t i = 0; i < X.size(); ++i) ASSERT_TRUE(cam.Project(truth * X[i], &z[i]));
      auto est = SolveBoardPose(cam, X, z);
      ASSERT_TRUE(est.ok()) << est.status().message();
      EXPECT_LT((est->T_C_B.t - truth.t).norm(), 1e-9);
      EXPECT_LT(AngleBetween(est->T_C_B.q, truth.q), 1e-9);
      EXPECT_LT(est->rms_px, 1e-8);
      // With 0.2 px noise: error within a few sigma of the reported covariance.
      std::vector<Eigen::Vector2d> zn = z;
      for (auto& p : zn) p += 0.2 * Eigen::Vector2d(n(rng), n(rng));
      auto noisy = SolveBoardPose(cam, X, zn);
      ASSERT_TRUE(noisy.ok());
      // rms_px is the RMS of the 2-D error: sqrt(2) sigma, less the 6 fitted DoF.
      const double expected = 0.2 * std::sqrt(2.0 * (2.0 * X.size() - 6) / (2.0 * X.size()));
      EXPECT_NEAR(noisy->rms_px, expected, 0.05);
      const Vec6 e = Minus(noisy->T_C_B, truth);
      const double mahalanobis_sq = e.dot(noisy->covariance.ldlt().solve(e));
      EXPECT_LT(mahalanobis_sq, 30.0);  // chi-square 6 DoF, far tail
    }
  }
}

TEST(BoardPose, PlaneConventionNormalTowardsTheCamera) {
  const Pose T_C_B(ExpQuat<double>(Vec3(0.1, -0.2, 0.05)), Vec3(0.2, -0.1, 2.0));
  Vec3 n;
  double d;
  BoardPlaneInCamera(T_C_B, &n, &d);
  EXPECT_GT(d, 0);
  EXPECT_LT(n.z(), 0);  // towards the camera at the origin
  for (const Vec3& X : {Vec3(0, 0, 0), Vec3(0.5, 0.3, 0)}) EXPECT_NEAR(n.dot(T_C_B * X) + d, 0, 1e-12);
}

TEST(BoardPose, TooFewCornersIsAnError) {
  const CameraModel cam(PinholeIntrinsics{500, 500, 320, 240, DistortionModel::kNone, {}, 640, 480});
  auto r = SolveBoardPose(cam, {Vec3(0, 0, 0), Vec3(1, 0, 0)}, {Eigen::Vector2d(1, 1), Eigen::Vector2d(2, 2)});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("at least 4 corners"), std::string::npos);
}

}  // namespace
}  // namespace lvicalib
