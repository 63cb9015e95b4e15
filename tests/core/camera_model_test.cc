#include "lvicalib/camera_model.h"

#include <random>

#include <gtest/gtest.h>

namespace lvicalib {
namespace {

std::vector<PinholeIntrinsics> Models() {
  PinholeIntrinsics radtan{1100, 1095, 800.5, 600.3, DistortionModel::kRadTan,
                           {-0.12, 0.08, 2e-4, -1e-4}, 1600, 1200};
  PinholeIntrinsics radtan_k3 = radtan;
  radtan_k3.coeffs = {-0.26637, -0.03859, 0.00178, -0.00028};
  radtan_k3.radtan_k3 = 0.23839;
  PinholeIntrinsics equi{460, 461, 320.4, 240.2, DistortionModel::kEquidistant,
                         {0.1, 0.01, -0.002, 0.0005}, 640, 480};
  PinholeIntrinsics none{500, 500, 320, 240, DistortionModel::kNone, {0, 0, 0, 0}, 640, 480};
  return {radtan, radtan_k3, equi, none};
}

TEST(CameraModel, DistortionJacobianMatchesNumericDifferentiation) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  for (const auto& k : Models()) {
    const CameraModel cam(k);
    for (int i = 0; i < 100; ++i) {
      const Eigen::Vector2d m(u(rng), u(rng));
      Eigen::Matrix2d J;
      cam.Distort(m, &J);
      Eigen::Matrix2d N;
      const double h = 1e-7;
      for (int c = 0; c < 2; ++c) {
        const Eigen::Vector2d d = Eigen::Vector2d::Unit(c) * h;
        N.col(c) = (cam.Distort(m + d) - cam.Distort(m - d)) / (2 * h);
      }
      EXPECT_LT((J - N).norm(), 1e-7 * std::max(1.0, J.norm())) << DistortionModelName(k.distortion) << "\n" << J << "\n" << N;
    }
  }
}

TEST(CameraModel, UndistortInvertsDistortAndProjectInvertsUnproject) {
  std::mt19937 rng(2);
  for (const auto& k : Models()) {
    const CameraModel cam(k);
    std::uniform_real_distribution<double> pu(0, k.width), pv(0, k.height);
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector2d uv(pu(rng), pv(rng));
      Eigen::Vector3d ray;
      ASSERT_TRUE(cam.Unproject(uv, &ray)) << DistortionModelName(k.distortion);
      Eigen::Vector2d back;
      ASSERT_TRUE(cam.Project(ray * 2.5, &back));
      EXPECT_LT((back - uv).norm(), 1e-8) << DistortionModelName(k.distortion);
    }
  }
}

TEST(CameraModel, ProjectionJacobianMatchesNumericDifferentiation) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (const auto& k : Models()) {
    const CameraModel cam(k);
    for (int i = 0; i < 100; ++i) {
      const Eigen::Vector3d p(u(rng), u(rng), 2.0 + u(rng));
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J, N;
      ASSERT_TRUE(cam.Project(p, &uv, &J));
      const double h = 1e-6;
      for (int c = 0; c < 3; ++c) {
        Eigen::Vector2d a, b;
        cam.Project(p + Eigen::Vector3d::Unit(c) * h, &a);
        cam.Project(p - Eigen::Vector3d::Unit(c) * h, &b);
        N.col(c) = (a - b) / (2 * h);
      }
      EXPECT_LT((J - N).norm(), 1e-5 * J.norm()) << DistortionModelName(k.distortion);
    }
  }
  const CameraModel cam(Models()[0]);
  Eigen::Vector2d uv;
  EXPECT_FALSE(cam.Project(Eigen::Vector3d(0, 0, -1), &uv));
}

}  // namespace
}  // namespace lvicalib
