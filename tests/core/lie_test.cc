#include "lvicalib/lie.h"

#include <random>

#include <gtest/gtest.h>

namespace lvicalib {
namespace {

constexpr double kPi = M_PI;

Vec3 RandomAxis(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Vec3(n(rng), n(rng), n(rng)).normalized();
}

Vec3 RandomRotationVector(std::mt19937& rng, double max_angle = kPi - 1e-3) {
  std::uniform_real_distribution<double> u(0.0, max_angle);
  return RandomAxis(rng) * u(rng);
}

Pose RandomPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  return Pose(ExpQuat<double>(RandomRotationVector(rng)), Vec3(u(rng), u(rng), u(rng)));
}

double RotationError(const Mat3& a, const Mat3& b) { return LogSO3(a.transpose() * b).norm(); }

TEST(Lie, SkewIsCrossProduct) {
  const Vec3 a(0.3, -1.2, 2.0), b(-0.7, 0.1, 0.5);
  EXPECT_LT((Skew(a) * b - a.cross(b)).norm(), 1e-15);
}

TEST(Lie, ExpMatchesAngleAxis) {
  std::mt19937 rng(1);
  for (int i = 0; i < 100; ++i) {
    const Vec3 w = RandomRotationVector(rng);
    const Mat3 expected = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    EXPECT_LT((ExpSO3(w) - expected).norm(), 1e-14);
  }
}

TEST(Lie, ExpLogRoundTripNearIdentityAndNearPi) {
  std::mt19937 rng(2);
  // Named edge cases: tiny angles, Ceres' SmallDelta, just below pi.
  const std::vector<double> angles = {0.0, 1e-12, 1e-9, 1e-6, 1e-3, 0.5, 2.0, kPi - 1e-3,
                                      kPi - 1e-6, kPi - 1e-9};
  for (double angle : angles) {
    for (int k = 0; k < 20; ++k) {
      const Vec3 w = RandomAxis(rng) * angle;
      const Mat3 R = ExpSO3(w);
      const Vec3 w_back = LogSO3(R);
      // Near pi the axis sign is only defined up to +-; compare rotations, and
      // the vector itself when the angle is clearly below pi.
      EXPECT_LT(RotationError(ExpSO3(w_back), R), 1e-12) << "angle " << angle;
      if (angle < kPi - 1e-4) {
        EXPECT_LT((w_back - w).norm(), 1e-12 * std::max(1.0, angle)) << "angle " << angle;
      }
      EXPECT_NEAR(w_back.norm(), angle, 1e-9) << "angle " << angle;
    }
  }
  // Exactly pi.
  const Mat3 R_pi = Eigen::AngleAxisd(kPi, Vec3::UnitY()).toRotationMatrix();
  EXPECT_NEAR(LogSO3(R_pi).norm(), kPi, 1e-12);
  EXPECT_LT(RotationError(ExpSO3(LogSO3(R_pi)), R_pi), 1e-12);
}

TEST(Lie, LogIsInsensitiveToQuaternionSign) {
  const Quat q = ExpQuat<double>(Vec3(0.4, -0.2, 1.1));
  Quat neg = q;
  neg.coeffs() = -q.coeffs();
  EXPECT_LT((LogQuat(q) - LogQuat(neg)).norm(), 1e-15);
}

// Tangent-space central differences of a function f: R^3 -> SO(3), expressed
// as right perturbations of f's value: J(:, i) = Log(f(x)^T f(x + h e_i)) / h.
template <typename F>
Mat3 NumericRightJacobian(F f, const Vec3& x) {
  const double h = 1e-6;
  Mat3 J;
  for (int i = 0; i < 3; ++i) {
    const Vec3 dx = Vec3::Unit(i) * h;
    const Mat3 Rp = f(x + dx), Rm = f(x - dx), R0 = f(x);
    J.col(i) = (LogSO3(R0.transpose() * Rp) - LogSO3(R0.transpose() * Rm)) / (2 * h);
  }
  return J;
}

TEST(Lie, RightJacobianMatchesNumericDifferentiation) {
  std::mt19937 rng(3);
  std::vector<Vec3> points = {Vec3(1e-9, 0, 0), Vec3(0, 1e-7, 2e-7)};
  for (int i = 0; i < 100; ++i) points.push_back(RandomRotationVector(rng, kPi - 0.1));
  for (const Vec3& w : points) {
    const Mat3 numeric = NumericRightJacobian([](const Vec3& x) { return ExpSO3(x); }, w);
    const Mat3 analytic = RightJacobianSO3(w);
    EXPECT_LT((numeric - analytic).norm(), 1e-7)
        << "w = " << w.transpose() << "\nnumeric\n" << numeric << "\nanalytic\n" << analytic;
  }
}

TEST(Lie, RightJacobianInverseIsTheInverseAndMatchesLogDerivative) {
  std::mt19937 rng(4);
  for (int i = 0; i < 100; ++i) {
    const Vec3 w = RandomRotationVector(rng, kPi - 0.1);
    EXPECT_LT((RightJacobianInverseSO3(w) * RightJacobianSO3(w) - Mat3::Identity()).norm(), 1e-10);
    // d Log(R Exp(d)) / d d at d = 0 is Jr^-1(Log R).
    const Mat3 R = ExpSO3(w);
    const double h = 1e-6;
    Mat3 numeric;
    for (int k = 0; k < 3; ++k) {
      const Vec3 d = Vec3::Unit(k) * h;
      numeric.col(k) = (LogSO3(R * ExpSO3(d)) - LogSO3(R * ExpSO3(-d))) / (2 * h);
    }
    EXPECT_LT((numeric - RightJacobianInverseSO3(w)).norm(), 1e-7);
  }
  EXPECT_LT((RightJacobianInverseSO3(Vec3(1e-9, 0, 0)) - Mat3::Identity()).norm(), 1e-8);
}

TEST(Lie, LeftJacobianRelation) {
  std::mt19937 rng(5);
  for (int i = 0; i < 50; ++i) {
    const Vec3 w = RandomRotationVector(rng, 3.0);
    // Jl = R Jr.
    EXPECT_LT((LeftJacobianSO3(w) - ExpSO3(w) * RightJacobianSO3(w)).norm(), 1e-12);
  }
}

TEST(Lie, PoseCompositionInverseAndPointMapping) {
  std::mt19937 rng(6);
  for (int i = 0; i < 50; ++i) {
    const Pose T_A_B = RandomPose(rng), T_B_C = RandomPose(rng);
    const Vec3 p_C(0.3, -0.4, 1.5);
    const Pose T_A_C = T_A_B * T_B_C;
    EXPECT_LT((T_A_C * p_C - T_A_B * (T_B_C * p_C)).norm(), 1e-12);
    EXPECT_LT((T_A_C.Matrix() - T_A_B.Matrix() * T_B_C.Matrix()).norm(), 1e-12);
    const Pose I = T_A_B * T_A_B.Inverse();
    EXPECT_LT(AngleBetween(I.q, Quat::Identity()), 1e-12);
    EXPECT_LT(I.t.norm(), 1e-12);
    EXPECT_LT((Pose::FromMatrix(T_A_B.Matrix()).Matrix() - T_A_B.Matrix()).norm(), 1e-12);
  }
}

TEST(Lie, PlusMinusRoundTrip) {
  std::mt19937 rng(7);
  for (int i = 0; i < 100; ++i) {
    const Pose a = RandomPose(rng), b = RandomPose(rng);
    const Vec6 d = Minus(a, b);
    const Pose b_plus = Plus(b, d);
    EXPECT_LT(AngleBetween(b_plus.q, a.q), 1e-12);
    EXPECT_LT((b_plus.t - a.t).norm(), 1e-12);
    Vec6 small;
    small << RandomRotationVector(rng, 1.0), Vec3(0.1, -0.2, 0.3);
    EXPECT_LT((Minus(Plus(a, small), a) - small).norm(), 1e-12);
  }
}

TEST(Lie, PlusIsARightPerturbation) {
  const Pose T(ExpQuat<double>(Vec3(0.2, 0.5, -0.3)), Vec3(1, 2, 3));
  Vec6 d;
  d << 0.01, -0.02, 0.03, 0.1, 0.2, 0.3;
  const Pose P = Plus(T, d);
  EXPECT_LT((P.R() - T.R() * ExpSO3(d.head<3>())).norm(), 1e-14);
  EXPECT_LT((P.t - (T.t + d.tail<3>())).norm(), 1e-14);
}

TEST(Lie, Se3ExpLogRoundTripAndScrewMotion) {
  std::mt19937 rng(8);
  for (int i = 0; i < 100; ++i) {
    Vec6 xi;
    xi << RandomRotationVector(rng, 3.0), Vec3(0.5, -1.0, 2.0) * (i % 5);
    const Vec6 back = LogSE3(ExpSE3(xi));
    EXPECT_LT((back - xi).norm(), 1e-9) << xi.transpose();
  }
  // A pure translation is a straight line; a rotation about z with a
  // translation along z is a helix whose step equals the translation.
  Vec6 helix;
  helix << 0, 0, kPi / 2, 0, 0, 1;
  const Pose T = ExpSE3(helix);
  EXPECT_NEAR(T.t.z(), 1.0, 1e-12);
  EXPECT_NEAR(std::hypot(T.t.x(), T.t.y()), 0.0, 1e-12);
}

TEST(Lie, RollPitchYawConvention) {
  // R = Rz(yaw) Ry(pitch) Rx(roll).
  const double r = 0.3, p = -0.4, y = 1.2;
  const Mat3 R = RotationFromRpy(r, p, y);
  const Mat3 expected = ExpSO3(Vec3(0, 0, y)) * ExpSO3(Vec3(0, p, 0)) * ExpSO3(Vec3(r, 0, 0));
  EXPECT_LT((R - expected).norm(), 1e-14);
  EXPECT_LT((RpyFromRotation(R) - Vec3(r, p, y)).norm(), 1e-12);
  // The paper's table values (89.05, 1.09, 90.82 degrees) round-trip.
  const Vec3 rpy = Vec3(89.0547, 1.0927, 90.8185) * kPi / 180.0;
  EXPECT_LT((RpyFromRotation(RotationFromRpy(rpy.x(), rpy.y(), rpy.z())) - rpy).norm(), 1e-12);
  std::mt19937 rng(9);
  for (int i = 0; i < 100; ++i) {
    const Mat3 Ri = ExpSO3(RandomRotationVector(rng));
    const Vec3 a = RpyFromRotation(Ri);
    EXPECT_LT(RotationError(RotationFromRpy(a.x(), a.y(), a.z()), Ri), 1e-10);
  }
  // Gimbal lock: the rotation is still reproduced.
  const Mat3 lock = RotationFromRpy(0.7, kPi / 2, 0.2);
  const Vec3 a = RpyFromRotation(lock);
  EXPECT_LT(RotationError(RotationFromRpy(a.x(), a.y(), a.z()), lock), 1e-9);
}

TEST(Lie, QuaternionXyzwOrder) {
  const Quat q = QuatFromXyzw(0.1, 0.2, 0.3, 0.9);
  const Eigen::Vector4d c = QuatToXyzw(q);
  const Eigen::Vector4d expected = Eigen::Vector4d(0.1, 0.2, 0.3, 0.9).normalized();
  EXPECT_LT((c - expected).norm(), 1e-15);
  EXPECT_NEAR(q.w(), expected(3), 1e-15);
}

TEST(Lie, InterpolationIsConstantRate) {
  const Pose a(ExpQuat<double>(Vec3(0.1, 0.2, 0.3)), Vec3(0, 0, 0));
  const Vec3 w(0.0, 0.0, 1.0);
  const Pose b(a.q * ExpQuat<double>(w), Vec3(1, 2, 3));
  const Pose m = InterpolateAt(0, a, 1000, b, 250);
  EXPECT_LT(AngleBetween(m.q, a.q * ExpQuat<double>(Vec3(0.25 * w))), 1e-14);
  EXPECT_LT((m.t - Vec3(0.25, 0.5, 0.75)).norm(), 1e-14);
  EXPECT_LT(AngleBetween(InterpolateAt(0, a, 1000, b, 1000).q, b.q), 1e-14);
}

TEST(Lie, NearestRotationIsKabsch) {
  std::mt19937 rng(10);
  std::normal_distribution<double> n(0, 1);
  const Mat3 R = ExpSO3(Vec3(0.3, -1.2, 2.0));
  Mat3 H = Mat3::Zero();
  for (int i = 0; i < 20; ++i) {
    const Vec3 b(n(rng), n(rng), n(rng));
    H += (R * b + 0.01 * Vec3(n(rng), n(rng), n(rng))) * b.transpose();
  }
  EXPECT_LT(RotationError(NearestRotation(H), R), 0.01);
  // A reflection is turned into the closest proper rotation.
  const Mat3 mirror = Vec3(1, 1, -1).asDiagonal();
  EXPECT_NEAR(NearestRotation(mirror).determinant(), 1.0, 1e-12);
  EXPECT_LT((NearestRotation(R) - R).norm(), 1e-12);
}

}  // namespace
}  // namespace lvicalib
