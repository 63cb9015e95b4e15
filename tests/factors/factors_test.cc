// The Ceres factors: manifold invariants, every factor's Jacobians against
// numeric differentiation through its manifolds (ceres::GradientChecker),
// and the preintegration against direct integration and re-integration.
#include <random>

#include <ceres/manifold_test_utils.h>
#include <ceres/sphere_manifold.h>
#include <gtest/gtest.h>

#include "factors/bias_random_walk_factor.h"
#include "factors/camera_imu_reprojection_factor.h"
#include "factors/camera_lidar_plane_factor.h"
#include "factors/extrinsic_prior_factor.h"
#include "factors/imu_preintegration_factor.h"
#include "factors/lidar_imu_pose_drift_factor.h"
#include "factors/lidar_imu_pose_factor.h"
#include "factors/scan_drift_walk_factor.h"
#include "factors/right_quaternion_manifold.h"
#include "lvicalib/imu_integration.h"
#include "lvicalib/sim/rig_motion.h"
#include "lvicalib/sim/scenario.h"
#include "lvicalib/sim/sensors.h"

namespace lvicalib {
namespace {

std::mt19937 rng(11);
double N() { return std::normal_distribution<double>(0.0, 1.0)(rng); }
Vec3 RandomVec(double s) { return Vec3(N(), N(), N()) * s; }
Pose RandomPose(double angle = 1.0, double t = 1.0) {
  return Pose(ExpQuat<double>(RandomVec(angle)), RandomVec(t));
}
std::vector<double> Block(const Pose& T) {
  std::vector<double> b(7);
  PoseToBlock(T, b.data());
  return b;
}

TEST(RightQuaternionManifold, InvariantsHold) {
  using namespace ceres;  // NOLINT: the macro names Ceres' helpers unqualified
  const RightQuaternionManifold m;
  for (int i = 0; i < 50; ++i) {
    // y within pi of x (q and -q are one rotation; Minus returns the shorter way).
    const Quat x = ExpQuat<double>(RandomVec(1.0));
    const Quat y = x * ExpQuat<double>(Vec3(RandomVec(1.0).normalized() * (3.0 * std::abs(std::sin(N())))));
    const Vec3 d = RandomVec(0.3);
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(m, Eigen::Vector4d(x.coeffs()), Vec3(d), Eigen::Vector4d(y.coeffs()), 1e-9);
  }
  // Edge cases: tiny deltas and rotations just below pi.
  const Quat x = ExpQuat<double>(Vec3(0.3, -0.2, 0.1));
  const Quat y = x * ExpQuat<double>(Vec3(M_PI - 1e-6, 0, 0));
  EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(m, Eigen::Vector4d(x.coeffs()), Vec3(1e-9, 0, 0), Eigen::Vector4d(y.coeffs()),
                                       1e-6);
}

TEST(RightQuaternionManifold, PoseManifoldInvariantsHold) {
  using namespace ceres;  // NOLINT
  const PoseManifold pm;
  Eigen::Matrix<double, 7, 1> px, py;
  PoseToBlock(RandomPose(), px.data());
  PoseToBlock(RandomPose(), py.data());
  Vec6 dp;
  dp << RandomVec(0.2), RandomVec(0.2);
  EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(pm, px, dp, py, 1e-9);
}

TEST(RightQuaternionManifold, IsTheRightPerturbationOfLie) {
  const RightQuaternionManifold m;
  const Quat q = ExpQuat<double>(RandomVec(1.0));
  const Vec3 d(0.01, -0.02, 0.03);
  Quat out;
  m.Plus(q.coeffs().data(), d.data(), out.coeffs().data());
  EXPECT_LT(AngleBetween(out, q * ExpQuat<double>(d)), 1e-12);
  EXPECT_GT(AngleBetween(out, ExpQuat<double>(d) * q), 1e-6);  // not the left perturbation
}

// Jacobian check of a cost function at the given blocks: the analytic
// ambient Jacobians it hands Ceres, taken to the tangent by each manifold's
// PlusJacobian, against tangent-space central differences through the
// manifold's Plus, (r(Plus(x, h e_i)) - r(Plus(x, -h e_i))) / 2h. An entry is
// bad when it is off by more than `precision` relative to its block's
// largest entry. (ceres::GradientChecker, tried first, differentiates the
// ambient quaternion coefficients and reported 0.3 % errors on rotation
// columns that this tangent check and residuals_test confirm to 1e-9.)
void ExpectJacobiansCorrect(const ceres::CostFunction& f, std::vector<std::vector<double>> blocks,
                            const std::vector<const ceres::Manifold*>& manifolds, double precision = 1e-6) {
  const int m = f.num_residuals();
  std::vector<double*> ptrs;
  for (auto& b : blocks) ptrs.push_back(b.data());
  std::vector<std::vector<double>> ambient(blocks.size());
  std::vector<double*> jac;
  for (size_t b = 0; b < blocks.size(); ++b) {
    ambient[b].resize(m * blocks[b].size());
    jac.push_back(ambient[b].data());
  }
  std::vector<double> r0(m);
  ASSERT_TRUE(f.Evaluate(ptrs.data(), r0.data(), jac.data())) << "the cost function failed to evaluate";
  for (size_t b = 0; b < blocks.size(); ++b) {
    const int n = static_cast<int>(blocks[b].size());
    const int k = manifolds[b] ? manifolds[b]->TangentSize() : n;
    Eigen::MatrixXd P = Eigen::MatrixXd::Identity(n, k);
    if (manifolds[b]) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Pr(n, k);
      manifolds[b]->PlusJacobian(blocks[b].data(), Pr.data());
      P = Pr;
    }
    const Eigen::MatrixXd user =
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(ambient[b].data(), m, n) * P;
    Eigen::MatrixXd numeric(m, k);
    const double h = 1e-6;
    const std::vector<double> x0 = blocks[b];
    for (int i = 0; i < k; ++i) {
      std::vector<double> rp(m), rm(m), d(k, 0.0);
      for (double sign : {1.0, -1.0}) {
        d[i] = sign * h;
        if (manifolds[b]) {
          manifolds[b]->Plus(x0.data(), d.data(), blocks[b].data());
        } else {
          blocks[b] = x0;
          blocks[b][i] += sign * h;
        }
        ASSERT_TRUE(f.Evaluate(ptrs.data(), sign > 0 ? rp.data() : rm.data(), nullptr));
      }
      blocks[b] = x0;
      for (int j = 0; j < m; ++j) numeric(j, i) = (rp[j] - rm[j]) / (2 * h);
    }
    const double scale = std::max(1.0, user.cwiseAbs().maxCoeff());
    EXPECT_LE((user - numeric).cwiseAbs().maxCoeff(), precision * scale)
        << "block " << b << "\nanalytic:\n" << user << "\nnumeric:\n" << numeric;
  }
}

const PoseManifold kPose;

// A state placed with an offset of up to ~20 ms, turning at ~1 rad/s and
// moving at ~1 m/s: the clock-offset blocks' Jacobians are not trivial.
ClockShift RandomShift() {
  ClockShift c;
  c.rate.omega_I = RandomVec(1.0);
  c.rate.v_W = RandomVec(1.0);
  c.dt0_s = 0.01 * N();
  return c;
}
const ceres::SphereManifold<3> kSphere;

TEST(Factors, CameraImuReprojectionJacobians) {
  PinholeIntrinsics k;
  k.fu = 800;
  k.fv = 790;
  k.cu = 400;
  k.cv = 300;
  k.distortion = DistortionModel::kRadTan;
  k.coeffs = {-0.1, 0.05, 1e-4, -1e-4};
  k.width = 800;
  k.height = 600;
  const CameraModel cam(k);
  for (int i = 0; i < 100; ++i) {
    const Pose T_I_C = RandomPose(1.0, 0.1);
    const Pose T_W_I = RandomPose(1.0, 0.5);
    // A point 2 m in front of the camera.
    const Vec3 X_W = (T_W_I * T_I_C) * Vec3(0.3 * N(), 0.2 * N(), 2.0);
    const CameraImuReprojectionFactor f(&cam, X_W, Eigen::Vector2d(400 + N(), 300 + N()), 0.5, RandomShift());
    ExpectJacobiansCorrect(f, {Block(T_W_I), Block(T_I_C), {0.01 * N()}}, {&kPose, &kPose, nullptr}, 1e-6);
  }
}

TEST(Factors, LidarImuPoseJacobians) {
  for (int i = 0; i < 100; ++i) {
    Mat6 A = Mat6::Random() * 0.01;
    const Pose T1 = RandomPose(), Tk = RandomPose(), L = RandomPose(1.0, 0.2);
    Vec6 noise;
    noise << RandomVec(0.05), RandomVec(0.05);
    const Pose z = Plus(L.Inverse() * T1.Inverse() * Tk * L, noise);
    const LidarImuPoseFactor f(z, A * A.transpose() + Mat6::Identity() * 1e-4, RandomShift(), RandomShift());
    ExpectJacobiansCorrect(f, {Block(T1), Block(Tk), Block(L), {0.01 * N()}}, {&kPose, &kPose, &kPose, nullptr},
                           1e-6);
  }
}

// The drift model's scan-pose factor: the plain factor's residual less the
// whitened drift (at d = 0 the two agree to the last bit), and its
// Jacobians, the drift block's among them, against differences.
TEST(Factors, LidarImuPoseDriftJacobiansAndResidual) {
  for (int i = 0; i < 100; ++i) {
    Mat6 A = Mat6::Random() * 0.01;
    const Mat6 C = A * A.transpose() + Mat6::Identity() * 1e-4;
    const Pose T1 = RandomPose(), Tk = RandomPose(), L = RandomPose(1.0, 0.2);
    Vec6 noise;
    noise << RandomVec(0.05), RandomVec(0.05);
    const Pose z = Plus(L.Inverse() * T1.Inverse() * Tk * L, noise);
    const ClockShift s1 = RandomShift(), sk = RandomShift();
    const LidarImuPoseDriftFactor f(z, C, s1, sk);
    ASSERT_TRUE(f.ok()) << f.failure();
    std::vector<double> d(6);
    for (double& v : d) v = 0.01 * N();
    std::vector<std::vector<double>> blocks = {Block(T1), Block(Tk), Block(L), {0.01 * N()}, d};
    ExpectJacobiansCorrect(f, blocks, {&kPose, &kPose, &kPose, nullptr, nullptr}, 1e-6);

    const LidarImuPoseFactor plain(z, C, s1, sk);
    std::vector<double> zero(6, 0.0);
    const double* x_drift[] = {blocks[0].data(), blocks[1].data(), blocks[2].data(), blocks[3].data(), d.data()};
    const double* x_zero[] = {blocks[0].data(), blocks[1].data(), blocks[2].data(), blocks[3].data(), zero.data()};
    Vec6 r_plain, r_zero, r_drift;
    ASSERT_TRUE(plain.Evaluate(x_zero, r_plain.data(), nullptr));
    ASSERT_TRUE(f.Evaluate(x_zero, r_zero.data(), nullptr));
    ASSERT_TRUE(f.Evaluate(x_drift, r_drift.data(), nullptr));
    EXPECT_EQ(r_zero, r_plain);
    // S (r - d) with S^T S = C^-1: |r_plain - r_drift|^2 = d^T C^-1 d.
    const Vec6 dv = Eigen::Map<const Vec6>(d.data());
    const Vec6 diff = r_plain - r_drift;
    EXPECT_NEAR(diff.squaredNorm(), dv.dot(C.inverse() * dv), 1e-9 * dv.dot(C.inverse() * dv));
  }
}

TEST(Factors, ScanDriftWalkJacobiansAndWhitening) {
  for (int i = 0; i < 50; ++i) {
    Mat6 A = Mat6::Random() * 0.01;
    const Mat6 Q = A * A.transpose() + Mat6::Identity() * 1e-6;
    std::vector<double> da(6), dk(6);
    for (double& v : da) v = 0.01 * N();
    for (double& v : dk) v = 0.01 * N();
    const ScanDriftWalkFactor walk(Q, false), origin(Q, true);
    ASSERT_TRUE(walk.ok() && origin.ok());
    ASSERT_EQ(walk.parameter_block_sizes().size(), 2u);
    ASSERT_EQ(origin.parameter_block_sizes().size(), 1u);
    ExpectJacobiansCorrect(walk, {da, dk}, {nullptr, nullptr}, 1e-6);
    ExpectJacobiansCorrect(origin, {dk}, {nullptr}, 1e-6);
    // The residual's squared norm is the step's Mahalanobis distance.
    Vec6 r;
    const double* x[] = {da.data(), dk.data()};
    ASSERT_TRUE(walk.Evaluate(x, r.data(), nullptr));
    const Vec6 step = Eigen::Map<const Vec6>(dk.data()) - Eigen::Map<const Vec6>(da.data());
    EXPECT_NEAR(r.squaredNorm(), step.dot(Q.inverse() * step), 1e-9 * step.dot(Q.inverse() * step));
  }
  // A growth that is not positive definite is refused with its reason.
  const ScanDriftWalkFactor bad(Mat6::Zero(), true);
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(bad.failure().find("scan drift walk"), std::string::npos) << bad.failure();
}

TEST(Factors, CameraLidarPlaneJacobians) {
  for (int i = 0; i < 100; ++i) {
    const PlaneObservation pl{RandomVec(1).normalized(), 2.0 + N() * 0.1};
    const PlaneObservation pc{RandomVec(1).normalized(), 1.5 + N() * 0.1};
    const Pose Ti = RandomPose(), Tj = RandomPose(), L = RandomPose(1, 0.2), C = RandomPose(1, 0.2);
    // Centres off the foot of the perpendicular: tilt and distance correlated.
    const auto centre = [](const PlaneObservation& p) {
      return Vec3(-p.d * p.n + (Mat3::Identity() - p.n * p.n.transpose()) * RandomVec(1));
    };
    const PlaneNoise noise{IsotropicPlaneCovariance(pl.n, centre(pl), 0.002, 0.003),
                           IsotropicPlaneCovariance(pc.n, centre(pc), 0.001, 0.001)};
    const CameraLidarPlaneFactor f(pl, pc, noise, Ti, Tj, L, C, RandomShift(), RandomShift());
    ExpectJacobiansCorrect(f, {Block(Ti), Block(Tj), Block(L), Block(C), {0.01 * N()}, {0.01 * N()}},
                           {&kPose, &kPose, &kPose, &kPose, nullptr, nullptr}, 1e-6);
  }
}

TEST(Factors, PriorAndBiasWalkJacobians) {
  for (int i = 0; i < 100; ++i) {
    Vec6 s;
    s << 0.01, 0.02, 0.03, 0.01, 0.02, 0.05;
    const Pose prior = RandomPose();
    Vec6 d;
    d << RandomVec(0.3), RandomVec(0.1);
    const ExtrinsicPriorFactor f(prior, s);
    ExpectJacobiansCorrect(f, {Block(Plus(prior, d))}, {&kPose}, 1e-6);
    const BiasRandomWalkFactor b(0.05, 5e-6, 5e-5);
    std::vector<double> vb_i(9), vb_j(9);
    for (auto* v : {&vb_i, &vb_j}) {
      for (double& x : *v) x = 0.01 * N();
    }
    ExpectJacobiansCorrect(b, {vb_i, vb_j}, {nullptr, nullptr});
  }
}

// A smooth IMU stream at 400 Hz (rates and specific forces as sinusoids).
std::vector<ImuSample> Stream(double seconds) {
  std::vector<ImuSample> s;
  const Vec3 a0 = RandomVec(1.0), w0 = RandomVec(0.5), ph = RandomVec(3.0);
  for (int k = 0; k <= static_cast<int>(seconds * 400); ++k) {
    const double t = k / 400.0;
    ImuSample x;
    x.t_ns = SecondsToNs(100.0 + t);
    for (int i = 0; i < 3; ++i) {
      x.omega_I(i) = w0(i) + 0.8 * std::sin(1.3 * (i + 1) * t + ph(i));
      x.accel_I(i) = a0(i) + 2.0 * std::sin(0.9 * (i + 1) * t + ph(i)) + (i == 2 ? 9.81 : 0.0);
    }
    s.push_back(x);
  }
  return s;
}

TEST(ImuPreintegration, AgreesWithDirectIntegrationAndReintegration) {
  const auto s = Stream(2.0);
  const ImuNoiseDensities noise{1e-4, 1.4e-3, 5e-6, 5e-5};
  const Vec3 g(0, 0, -9.81), b_g(0.002, -0.003, 0.001), b_a(0.05, -0.04, 0.08);
  const int64_t t_i = s[37].t_ns + 1234567, t_j = s[300].t_ns + 765432;  // between samples
  auto p = ImuPreintegration::Create(s, t_i, t_j, b_g, b_a, noise);
  ASSERT_TRUE(p.ok()) << p.status().message();
  // Direct integration from a random state, through interpolated end samples.
  NavState x{RandomPose(), RandomVec(1.0)};
  const NavState x_i = x;
  auto lerp = [&](int64_t t) {
    size_t k = 0;
    while (s[k + 1].t_ns < t) ++k;
    ImuSample m = s[k];
    const double w = NsToSeconds(t - s[k].t_ns) / NsToSeconds(s[k + 1].t_ns - s[k].t_ns);
    m.omega_I += w * (s[k + 1].omega_I - s[k].omega_I);
    m.accel_I += w * (s[k + 1].accel_I - s[k].accel_I);
    m.t_ns = t;
    return m;
  };
  std::vector<ImuSample> span{lerp(t_i)};
  for (const auto& m : s) {
    if (m.t_ns > t_i && m.t_ns < t_j) span.push_back(m);
  }
  span.push_back(lerp(t_j));
  for (size_t k = 0; k + 1 < span.size(); ++k) x = IntegrateImu(x, span[k], span[k + 1], g, b_g, b_a);
  Eigen::Matrix<double, 9, 1> vb_i, vb_j;
  vb_i << x_i.v_W, b_g, b_a;
  vb_j << x.v_W, b_g, b_a;
  const auto r = ImuPreintegrationFactor::Residual(*p, x_i.T_W_I, vb_i, x.T_W_I, vb_j, g, nullptr, nullptr,
                                                   nullptr, nullptr, nullptr);
  std::printf("preintegration vs direct integration over %.3f s: %.2e rad, %.2e m/s, %.2e m\n", p->dt(),
              r.head<3>().norm(), r.segment<3>(3).norm(), r.tail<3>().norm());
  EXPECT_LT(r.head<3>().norm(), 1e-5);
  EXPECT_LT(r.segment<3>(3).norm(), 1e-6);
  EXPECT_LT(r.tail<3>().norm(), 1e-5);
  // Bias Jacobians against re-integration: the first-order correction's
  // error is second order in the bias change.
  for (double scale : {1e-3, 1e-2}) {
    const Vec3 dbg = RandomVec(scale * 0.1), dba = RandomVec(scale);
    ImuPreintegration q = *p;
    q.Reintegrate(b_g + dbg, b_a + dba);
    const double eR = AngleBetween(p->DeltaR(b_g + dbg), q.DeltaR(b_g + dbg));
    const double eV = (p->DeltaV(b_g + dbg, b_a + dba) - q.DeltaV(b_g + dbg, b_a + dba)).norm();
    const double eP = (p->DeltaP(b_g + dbg, b_a + dba) - q.DeltaP(b_g + dbg, b_a + dba)).norm();
    const double uncorrected = (p->DeltaV(b_g, b_a) - q.DeltaV(b_g + dbg, b_a + dba)).norm();
    EXPECT_LT(eV, 0.02 * uncorrected) << scale;
    EXPECT_LT(eR, 10 * scale * scale + 1e-9) << scale;
    EXPECT_LT(eP, 10 * scale * scale + 1e-9) << scale;
  }
}

TEST(ImuPreintegration, FactorJacobians) {
  const auto s = Stream(1.0);
  const ImuNoiseDensities noise{1e-4, 1.4e-3, 5e-6, 5e-5};
  for (int i = 0; i < 100; ++i) {
    const Vec3 b_g0 = RandomVec(0.003), b_a0 = RandomVec(0.05);
    auto p = ImuPreintegration::Create(s, s[10].t_ns, s[10 + 20 + i].t_ns, b_g0, b_a0, noise);
    ASSERT_TRUE(p.ok());
    const ImuPreintegrationFactor f(&*p);
    std::vector<double> vb_i(9), vb_j(9);
    for (int k = 0; k < 9; ++k) {
      vb_i[k] = (k < 3 ? 1.0 : 0.01) * N();
      vb_j[k] = (k < 3 ? 1.0 : 0.01) * N();
    }
    // Biases far from the linearization point too.
    if (i % 10 == 0) vb_i[3] += 0.05;
    const Vec3 g = Vec3(0.1 * N(), 0.1 * N(), -1).normalized() * 9.81;
    ExpectJacobiansCorrect(f, {Block(RandomPose()), vb_i, Block(RandomPose()), vb_j, {g.x(), g.y(), g.z()}},
                           {&kPose, nullptr, &kPose, nullptr, &kSphere}, 1e-6);
  }
}

// The simulator's exact IMU (noise-free, no bias) of the default suite's
// analytic motion: the factor's residual at the true states is the
// preintegration's own integration error.
TEST(ImuPreintegration, ZeroResidualAtTheSimulatorsTruth) {
  auto loaded = sim::LoadScenario(std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/paper_suite.yaml");
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  sim::Scenario s = *loaded;
  s.imu.gyroscope_noise_density = s.imu.accelerometer_noise_density = 0;
  s.imu.gyroscope_random_walk = s.imu.accelerometer_random_walk = 0;
  s.imu.initial_gyro_bias.setZero();
  s.imu.initial_accel_bias.setZero();
  s.duration_s = 12.0;
  const sim::Timeline tl(s);
  const sim::RigMotion motion(s);
  sim::ImuSimulator sim_imu(s, tl, motion);
  std::vector<ImuSample> samples;
  for (int k = 0; k < tl.imu_samples; ++k) samples.push_back(sim_imu.Next());
  const int64_t t0 = samples.front().t_ns;
  const Vec3 g(0, 0, -s.gravity_m_s2);
  const ImuNoiseDensities noise{1e-4, 1.4e-3, 5e-6, 5e-5};
  double worst_R = 0, worst_v = 0, worst_p = 0;
  for (double start : {4.0, 6.3, 9.1}) {
    for (double span : {0.05, 0.5, 1.0}) {
      const int64_t t_i = t0 + SecondsToNs(start) + 1234567, t_j = t_i + SecondsToNs(span);
      auto p = ImuPreintegration::Create(samples, t_i, t_j, Vec3::Zero(), Vec3::Zero(), noise);
      ASSERT_TRUE(p.ok());
      const sim::RigState xi = motion.At(NsToSeconds(t_i - t0)), xj = motion.At(NsToSeconds(t_j - t0));
      Eigen::Matrix<double, 9, 1> vb_i = Eigen::Matrix<double, 9, 1>::Zero(), vb_j = vb_i;
      vb_i.head<3>() = xi.v_W;
      vb_j.head<3>() = xj.v_W;
      const auto r = ImuPreintegrationFactor::Residual(*p, xi.T_W_I, vb_i, xj.T_W_I, vb_j, g, nullptr, nullptr,
                                                       nullptr, nullptr, nullptr);
      worst_R = std::max(worst_R, r.head<3>().norm());
      worst_v = std::max(worst_v, r.segment<3>(3).norm());
      worst_p = std::max(worst_p, r.tail<3>().norm());
    }
  }
  std::printf("preintegration at the simulator's truth (spans up to 1 s): %.2e rad, %.2e m/s, %.2e m\n", worst_R,
              worst_v, worst_p);
  EXPECT_LT(worst_R, 1e-5);  // 3e-6 rad measured over 1 s (0.0002 degree)
  EXPECT_LT(worst_v, 1e-4);
  EXPECT_LT(worst_p, 2e-5);
}

// The preintegrated covariance against Monte Carlo: white noise of the
// configured densities on a fixed stream, residual spread at the truth.
TEST(ImuPreintegration, CovarianceMatchesMonteCarlo) {
  const auto clean = Stream(1.0);
  const ImuNoiseDensities noise{2e-3, 2e-2, 0, 0};
  const double rate = 400.0;
  const int64_t t_i = clean[10].t_ns, t_j = clean[210].t_ns;
  auto p0 = ImuPreintegration::Create(clean, t_i, t_j, Vec3::Zero(), Vec3::Zero(), noise);
  ASSERT_TRUE(p0.ok());
  // The noise-free deltas are the "truth" here.
  const Quat R0 = p0->DeltaR(Vec3::Zero());
  const Vec3 v0 = p0->DeltaV(Vec3::Zero(), Vec3::Zero()), q0 = p0->DeltaP(Vec3::Zero(), Vec3::Zero());
  Mat9 sample = Mat9::Zero();
  const int kRuns = 2000;
  for (int run = 0; run < kRuns; ++run) {
    std::vector<ImuSample> noisy = clean;
    for (auto& m : noisy) {
      m.omega_I += RandomVec(noise.gyro * std::sqrt(rate));
      m.accel_I += RandomVec(noise.accel * std::sqrt(rate));
    }
    auto p = ImuPreintegration::Create(noisy, t_i, t_j, Vec3::Zero(), Vec3::Zero(), noise);
    Eigen::Matrix<double, 9, 1> e;
    e << LogQuat<double>(R0.conjugate() * p->DeltaR(Vec3::Zero())), p->DeltaV(Vec3::Zero(), Vec3::Zero()) - v0,
        p->DeltaP(Vec3::Zero(), Vec3::Zero()) - q0;
    sample += e * e.transpose() / kRuns;
  }
  for (int i = 0; i < 9; ++i) {
    const double predicted = std::sqrt(p0->covariance()(i, i)), measured = std::sqrt(sample(i, i));
    EXPECT_NEAR(measured, predicted, 0.1 * predicted) << "state " << i;
  }
  std::printf("preintegration covariance vs Monte Carlo (%d runs): rotation sd %.3e vs %.3e rad, velocity %.3e vs "
              "%.3e m/s, position %.3e vs %.3e m\n",
              kRuns, std::sqrt(p0->covariance()(0, 0)), std::sqrt(sample(0, 0)), std::sqrt(p0->covariance()(3, 3)),
              std::sqrt(sample(3, 3)), std::sqrt(p0->covariance()(6, 6)), std::sqrt(sample(6, 6)));
}

}  // namespace
}  // namespace lvicalib
