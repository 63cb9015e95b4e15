// The three residual families: zero at the truth, analytic Jacobians against
// tangent-space central differences (STYLE.md section 4), 100 random states
// plus named edge cases each.
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "lvicalib/residuals/camera_imu_reprojection.h"
#include "lvicalib/residuals/camera_lidar_plane.h"
#include "lvicalib/residuals/lidar_imu_pose.h"
#include "lvicalib/residuals/time_offset.h"

namespace lvicalib {
namespace {

Pose RandomPose(std::mt19937& rng, double max_angle = 3.0, double max_t = 2.0) {
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, max_angle);
  const Vec3 axis = Vec3(n(rng), n(rng), n(rng)).normalized();
  return Pose(ExpQuat<double>(Vec3(axis * u(rng))), max_t * Vec3(n(rng), n(rng), n(rng)) / 2);
}

/// Numeric Jacobian of f with respect to the 6 tangent directions of pose x.
template <int R>
Eigen::Matrix<double, R, 6> Numeric(const std::function<Eigen::Matrix<double, R, 1>(const Pose&)>& f, const Pose& x) {
  Eigen::Matrix<double, R, 6> J;
  const double h = 1e-6;
  for (int i = 0; i < 6; ++i) {
    const Vec6 d = Vec6::Unit(i) * h;
    J.col(i) = (f(Plus(x, d)) - f(Plus(x, -d))) / (2 * h);
  }
  return J;
}

template <typename A, typename B>
void ExpectClose(const A& analytic, const B& numeric, double tol, const std::string& what) {
  const double err = (analytic - numeric).norm();
  EXPECT_LT(err, tol * std::max(1.0, numeric.norm())) << what << "\nanalytic\n" << analytic << "\nnumeric\n"
                                                       << numeric << "\n|diff| " << err;
}

TEST(CameraImuReprojection, ZeroAtTruthAndJacobians) {
  const CameraModel cam(PinholeIntrinsics{1100, 1100, 800.5, 600.3, DistortionModel::kRadTan,
                                          {-0.12, 0.08, 2e-4, -1e-4}, 1600, 1200});
  std::mt19937 rng(1);
  int checked = 0;
  for (int trial = 0; trial < 300 && checked < 100; ++trial) {
    const Pose T_I_C = RandomPose(rng, 3.0, 0.4);
    // A camera 2-3 m in front of the board corner.
    const Vec3 X_W(0.3, -0.2, 0.0);
    std::normal_distribution<double> g(0, 1);
    const Pose T_W_C(ExpQuat<double>(Vec3(0.2 * g(rng), 0.2 * g(rng), 0.5 * g(rng))),
                     Vec3(0.3 * g(rng), 0.3 * g(rng), -2.5 + 0.3 * g(rng)));
    const Pose T_W_I = T_W_C * T_I_C.Inverse();
    Eigen::Vector2d z;
    if (!cam.Project(T_W_C.Inverse() * X_W, &z)) continue;
    Eigen::Vector2d r;
    ReprojectionJacobians J;
    ASSERT_TRUE(CameraImuReprojectionResidual(cam, X_W, z, T_W_I, T_I_C, &r, &J));
    EXPECT_LT(r.norm(), 1e-6);  // px, rounding of the pose compositions at f = 1100 px
    const Eigen::Vector2d z_noisy = z + Eigen::Vector2d(1.5, -0.7);
    auto f_wi = [&](const Pose& x) {
      Eigen::Vector2d out;
      CameraImuReprojectionResidual(cam, X_W, z_noisy, x, T_I_C, &out);
      return out;
    };
    auto f_ic = [&](const Pose& x) {
      Eigen::Vector2d out;
      CameraImuReprojectionResidual(cam, X_W, z_noisy, T_W_I, x, &out);
      return out;
    };
    ExpectClose(J.d_r_d_T_W_I, Numeric<2>(f_wi, T_W_I), 1e-6, "d r / d T_W_I");
    ExpectClose(J.d_r_d_T_I_C, Numeric<2>(f_ic, T_I_C), 1e-6, "d r / d T_I_C");
    ++checked;
  }
  EXPECT_EQ(checked, 100);
  Eigen::Vector2d r;
  EXPECT_FALSE(CameraImuReprojectionResidual(cam, Vec3(0, 0, -5), Eigen::Vector2d::Zero(), Pose(), Pose(), &r));
}

TEST(LidarImuPose, ZeroAtTruthAndJacobians) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 100; ++trial) {
    const Pose T_W_I1 = RandomPose(rng), T_W_Ik = RandomPose(rng), T_I_L = RandomPose(rng, 3.0, 0.5);
    const Pose truth = T_I_L.Inverse() * T_W_I1.Inverse() * T_W_Ik * T_I_L;
    EXPECT_LT(LidarImuPoseResidual(truth, T_W_I1, T_W_Ik, T_I_L).norm(), 1e-12);
    // Away from the truth, so Jr^-1 is not the identity.
    Vec6 off;
    off << 0.2, -0.1, 0.3, 0.05, 0.02, -0.04;
    const Pose z = Plus(truth, off);
    LidarImuPoseJacobians J;
    LidarImuPoseResidual(z, T_W_I1, T_W_Ik, T_I_L, &J);
    using F = std::function<Vec6(const Pose&)>;
    ExpectClose(J.d_r_d_T_W_I1, Numeric<6>(F([&](const Pose& x) { return LidarImuPoseResidual(z, x, T_W_Ik, T_I_L); }), T_W_I1), 1e-6, "I1");
    ExpectClose(J.d_r_d_T_W_Ik, Numeric<6>(F([&](const Pose& x) { return LidarImuPoseResidual(z, T_W_I1, x, T_I_L); }), T_W_Ik), 1e-6, "Ik");
    ExpectClose(J.d_r_d_T_I_L, Numeric<6>(F([&](const Pose& x) { return LidarImuPoseResidual(z, T_W_I1, T_W_Ik, x); }), T_I_L), 1e-6, "I_L");
  }
  // Edge cases: identical poses (first scan), rotations near zero and near pi.
  const Pose I;
  LidarImuPoseJacobians J;
  const Vec6 r = LidarImuPoseResidual(I, I, I, Pose(ExpQuat<double>(Vec3(M_PI - 1e-6, 0, 0)), Vec3(0.1, 0, 0)), &J);
  EXPECT_LT(r.norm(), 1e-9);
  EXPECT_TRUE(J.d_r_d_T_I_L.allFinite());
}

TEST(LidarImuPose, RelativeScanPoseJacobiansAndCovariance) {
  std::mt19937 rng(12);
  std::normal_distribution<double> n(0, 1);
  using F = std::function<Vec6(const Pose&)>;
  for (int trial = 0; trial < 50; ++trial) {
    const Pose z_a = RandomPose(rng), z_k = RandomPose(rng);
    Mat6 A, B;
    for (int i = 0; i < 36; ++i) A(i / 6, i % 6) = 0.1 * n(rng), B(i / 6, i % 6) = 0.1 * n(rng);
    const Mat6 C_a = A * A.transpose(), C_k = B * B.transpose();
    Mat6 J_a, J_k;
    const RelativeScanPose rel = RelativeScanPoseBetween(z_a, C_a, z_k, C_k, &J_a, &J_k);
    EXPECT_LT(Minus(rel.z_T_La_Lk, z_a.Inverse() * z_k).norm(), 1e-12);
    ExpectClose(J_a, Numeric<6>(F([&](const Pose& x) { return Minus(x.Inverse() * z_k, rel.z_T_La_Lk); }), z_a), 1e-6,
                "d z_a_k / d z_a");
    ExpectClose(J_k, Numeric<6>(F([&](const Pose& x) { return Minus(z_a.Inverse() * x, rel.z_T_La_Lk); }), z_k), 1e-6,
                "d z_a_k / d z_k");
    ExpectClose(rel.covariance, J_a * C_a * J_a.transpose() + J_k * C_k * J_k.transpose(), 1e-12, "covariance");
  }
}

TEST(CameraLidarPlane, ZeroAtTruthAndJacobians) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 100; ++trial) {
    const Pose T_W_Ii = RandomPose(rng), T_W_Ij = RandomPose(rng);
    const Pose T_I_L = RandomPose(rng, 3.0, 0.5), T_I_C = RandomPose(rng, 3.0, 0.5);
    // A board plane in W seen from both sensors: n_W^T x + d_W = 0.
    const Vec3 n_W = Vec3(n(rng), n(rng), n(rng)).normalized();
    const double d_W = 3.0 + n(rng);
    auto plane_in = [&](const Pose& T_W_S) {
      // x_W = R x_S + t: n_W^T (R x_S + t) + d_W = 0.
      PlaneObservation p{T_W_S.R().transpose() * n_W, d_W + n_W.dot(T_W_S.t)};
      if (p.d < 0) {
        p.n = -p.n;
        p.d = -p.d;
      }
      return p;
    };
    const PlaneObservation L = plane_in(T_W_Ii * T_I_L), C = plane_in(T_W_Ij * T_I_C);
    // Both sensors on the same side of the board (as in a calibration).
    const Vec3 n_C_from_L = (T_I_C.Inverse() * T_W_Ij.Inverse() * T_W_Ii * T_I_L).R() * L.n;
    if (n_C_from_L.dot(C.n) < 0) continue;
    EXPECT_LT(CameraLidarPlaneResidual(L, C, T_W_Ii, T_W_Ij, T_I_L, T_I_C).norm(), 1e-9);
    PlaneObservation Ln = L;
    Ln.d += 0.05;
    Ln.n = (Ln.n + Vec3(0.02, -0.01, 0.03)).normalized();
    CameraLidarPlaneJacobians J;
    CameraLidarPlaneResidual(Ln, C, T_W_Ii, T_W_Ij, T_I_L, T_I_C, &J);
    using F = std::function<Vec4(const Pose&)>;
    ExpectClose(J.d_r_d_T_W_Ii, Numeric<4>(F([&](const Pose& x) { return CameraLidarPlaneResidual(Ln, C, x, T_W_Ij, T_I_L, T_I_C); }), T_W_Ii), 1e-6, "Ii");
    ExpectClose(J.d_r_d_T_W_Ij, Numeric<4>(F([&](const Pose& x) { return CameraLidarPlaneResidual(Ln, C, T_W_Ii, x, T_I_L, T_I_C); }), T_W_Ij), 1e-6, "Ij");
    ExpectClose(J.d_r_d_T_I_L, Numeric<4>(F([&](const Pose& x) { return CameraLidarPlaneResidual(Ln, C, T_W_Ii, T_W_Ij, x, T_I_C); }), T_I_L), 1e-6, "I_L");
    ExpectClose(J.d_r_d_T_I_C, Numeric<4>(F([&](const Pose& x) { return CameraLidarPlaneResidual(Ln, C, T_W_Ii, T_W_Ij, T_I_L, x); }), T_I_C), 1e-6, "I_C");
    // Measurement Jacobian, numerically over the 8 plane parameters.
    Eigen::Matrix<double, 4, 8> Jm;
    const double h = 1e-6;
    for (int k = 0; k < 8; ++k) {
      PlaneObservation Lp = Ln, Lm = Ln, Cp = C, Cm = C;
      double* vp = k < 3 ? &Lp.n(k) : k == 3 ? &Lp.d : k < 7 ? &Cp.n(k - 4) : &Cp.d;
      double* vm = k < 3 ? &Lm.n(k) : k == 3 ? &Lm.d : k < 7 ? &Cm.n(k - 4) : &Cm.d;
      *vp += h;
      *vm -= h;
      Jm.col(k) = (CameraLidarPlaneResidual(Lp, Cp, T_W_Ii, T_W_Ij, T_I_L, T_I_C) -
                   CameraLidarPlaneResidual(Lm, Cm, T_W_Ii, T_W_Ij, T_I_L, T_I_C)) / (2 * h);
    }
    ExpectClose(J.d_r_d_planes, Jm, 1e-6, "planes");
  }
}

// The clock-offset shift (residuals/time_offset.h): zero shift is the
// identity; its Jacobians against central differences in the pose's tangent
// and in delta; and against the exact motion of a constant-rate trajectory
// (rotation exact, translation first order).
TEST(TimeOffset, ShiftPoseInTimeJacobiansAndExactness) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < 100; ++i) {
    const Pose T = RandomPose(rng);
    const ImuRate rate{Vec3(n(rng), n(rng), n(rng)), Vec3(n(rng), n(rng), n(rng))};
    const double delta = 0.02 * n(rng);
    EXPECT_LT(Minus(ShiftPoseInTime(T, rate, 0.0), T).norm(), 1e-15);
    Mat6 J_T;
    Vec6 J_d;
    const Pose S = ShiftPoseInTime(T, rate, delta, &J_T, &J_d);
    const auto f = [&](const Pose& x) -> Vec6 { return Minus(ShiftPoseInTime(x, rate, delta), S); };
    ExpectClose(J_T, Numeric<6>(f, T), 1e-6, "d T(delta) / d T_W_I");
    const double h = 1e-6;
    const Vec6 num = (Minus(ShiftPoseInTime(T, rate, delta + h), S) - Minus(ShiftPoseInTime(T, rate, delta - h), S)) /
                     (2 * h);
    ExpectClose(J_d, num, 1e-6, "d T(delta) / d delta");
    // Constant body rate and velocity: R(t) = R Exp(w t) exactly, t(t) = t + v t.
    const Pose exact(T.q * ExpQuat<double>(Vec3(rate.omega_I * delta)), T.t + rate.v_W * delta);
    EXPECT_LT(Minus(S, exact).norm(), 1e-12);
  }
}

}  // namespace
}  // namespace lvicalib
