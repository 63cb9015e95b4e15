// The camera-IMU EKF on the simulator's short suite with exact corner
// measurements plus pixel noise (DESIGN.md section 8's fast mode): it must
// converge from the hand-eye rotation and a zero translation to the true
// T_I_C, with the truth inside its 3-sigma bounds.
#include <random>

#include <gtest/gtest.h>

#include "lvicalib/ekf/extrinsic_ekf.h"
#include "lvicalib/ekf/initialization.h"
#include "lvicalib/sim/sensors.h"

namespace lvicalib {
namespace {

// Scan-to-map odometry's error: white per sweep, plus (drift) a random walk
// that every later sweep shares, as when each keyframe joins the map at its
// own estimated pose.
struct ScanError {
  bool drift = false;
  bool model_drift = false;  ///< ExtrinsicEkf::Options::model_odometry_drift
  ExtrinsicEkf::ScanReference reference = ExtrinsicEkf::ScanReference::kLastKeyframe;
  bool expect_consistent = true;
};

// Returns the share of scan-pose updates gated.
double RunFilter(bool use_lidar, bool use_planes = false, ScanError scan_error = {}) {
  auto s = sim::LoadScenario(std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/short_test.yaml");
  EXPECT_TRUE(s.ok());
  if (!s.ok()) return -1;
  const sim::Timeline tl(*s);
  const sim::RigMotion motion(*s);
  const sim::Scene scene(*s);
  const CameraModel cam(s->camera.intrinsics);
  const Pose T_B_W = scene.T_W_B().Inverse();  // the filter's W is the board frame B
  const Pose T_I_C_true = s->T_I_C();
  std::vector<Vec3> X_B;
  for (int r = 0; r < s->board.rows; ++r)
    for (int c = 0; c < s->board.cols; ++c) X_B.emplace_back(c * s->board.spacing_m, r * s->board.spacing_m, 0);

  sim::ImuSimulator imu_sim(*s, tl, motion);
  std::vector<ImuSample> imu;
  std::vector<sim::RigState> truth;
  for (int k = 0; k < tl.imu_samples; ++k) {
    sim::RigState x;
    imu.push_back(imu_sim.Next(&x));
    truth.push_back(x);
  }
  auto still = EstimateStillStart(imu, s->gravity_m_s2);
  EXPECT_TRUE(still.ok());
  if (!still.ok()) return -1;

  // Initial guess: rotation 0.5 degree off (hand-eye does 0.05), translation zero.
  const Pose T_I_C0(T_I_C_true.q * ExpQuat<double>(Vec3(0.005, -0.006, 0.004)), Vec3::Zero());
  // The first board pose (still start): the IMU pose from it and the guess.
  const Pose T_B_C0 = T_B_W * truth[0].T_W_I * T_I_C_true;
  ImuState x0;
  x0.nav.T_W_I = T_B_C0 * T_I_C0.Inverse();
  x0.b_g = still->b_g;
  const Vec3 g_B = x0.nav.T_W_I.q * still->g_I;
  ExtrinsicEkf::MatX P0 = ExtrinsicEkf::MatX::Zero();
  const double deg = M_PI / 180;
  P0.diagonal().head<23>() << Vec3::Constant(std::pow(2 * deg, 2)), Vec3::Constant(0.3 * 0.3), Vec3::Constant(1e-4),
      Vec3::Constant(1e-6), Vec3::Constant(0.04), Eigen::Vector2d::Constant(std::pow(2 * deg, 2)),
      Vec3::Constant(std::pow(2 * deg, 2)), Vec3::Constant(0.3 * 0.3);
  const ImuNoise noise{s->imu.gyroscope_noise_density, s->imu.gyroscope_random_walk,
                       s->imu.accelerometer_noise_density, s->imu.accelerometer_random_walk};
  const Pose T_I_L_true = s->T_I_L();
  const Pose T_I_L0(T_I_L_true.q * ExpQuat<double>(Vec3(-0.006, 0.004, 0.005)), Vec3::Zero());
  P0.block<6, 6>(ExtrinsicEkf::kL, ExtrinsicEkf::kL).diagonal() << Vec3::Constant(std::pow(2 * deg, 2)),
      Vec3::Constant(0.3 * 0.3);
  // Clock offsets held at zero (zero variance): the measurements here are synchronous.
  ExtrinsicEkf::Options eo;
  eo.model_odometry_drift = scan_error.model_drift;
  eo.scan_reference = scan_error.reference;
  ExtrinsicEkf ekf(x0, g_B, T_I_C0, T_I_L0, 0.0, 0.0, P0, noise, eo);
  // Scan matching: the true T_L1_Lk with 2 mm / 0.02 degree noise, and with
  // drift a random walk that steps by the same at every fifth sweep (a
  // keyframe joining the map at its own estimated pose; 10 mm / 0.1 degree
  // after the 12 s).
  Mat6 scan_cov = Mat6::Zero();
  scan_cov.diagonal() << Vec3::Constant(std::pow(0.02 * deg, 2)), Vec3::Constant(0.002 * 0.002);
  const int keyframe_every = 5;
  Vec6 drift = Vec6::Zero();
  std::normal_distribution<double> unit(0, 1);
  int scan = 0;
  Pose T_W_L1;

  std::mt19937 rng(3);
  std::normal_distribution<double> px(0, 0.3);
  int j = 0;
  for (int k = 0; k + 1 < tl.imu_samples; ++k) {
    ekf.Propagate(imu[k], imu[k + 1]);
    if (use_lidar && scan < tl.scans && std::abs(tl.ScanStart(scan) - tl.ImuTime(k + 1)) < 1e-9) {
      const Pose T_W_Lk = truth[k + 1].T_W_I * T_I_L_true;
      if (scan == 0) T_W_L1 = T_W_Lk;
      Vec6 n, step;
      for (int i = 0; i < 6; ++i) n(i) = unit(rng) * std::sqrt(scan_cov(i, i));
      step.setZero();
      if (scan_error.drift) {
        for (int i = 0; i < 6; ++i) step(i) = unit(rng) * std::sqrt(scan_cov(i, i));
      }
      // The map's drift moves the sweep's pose in L1 (on the left).
      const Pose z0 = Plus(T_W_L1.Inverse() * T_W_Lk, n);
      const Quat q_drift = ExpQuat<double>(Vec3(drift.head<3>()));
      const Pose z(q_drift * z0.q, q_drift * (z0.t + drift.tail<3>()));
      const bool keyframe = scan_error.drift && scan > 0 && scan % keyframe_every == 0;
      ekf.UpdateScanPose(z, scan_cov, keyframe);
      if (keyframe) {
        // The sweep joins the map at its own estimated pose: the map's error
        // from now on takes a step of a match's error, in L1.
        drift.head<3>() += z.R() * step.head<3>();
        drift.tail<3>() += step.tail<3>() + z.t.cross(z.R() * step.head<3>());
      }
      if (use_planes) {
        // The board plane in L_k (normal towards the LiDAR), 0.1 degree / 3 mm noise.
        const Pose T_L_B = (T_B_W * T_W_Lk).Inverse();
        PlaneObservation pl{T_L_B.R().col(2), -T_L_B.R().col(2).dot(T_L_B.t)};
        if (pl.d < 0) pl = PlaneObservation{-pl.n, -pl.d};
        pl.n = (pl.n + 0.1 * deg * Vec3(unit(rng), unit(rng), unit(rng))).normalized();
        pl.d += 0.003 * unit(rng);
        ekf.HoldScanPlane(pl, IsotropicPlaneCovariance(pl.n, -pl.d * pl.n, 0.1 * deg, 0.003));
      }
      ++scan;
    }
    // Images fall between IMU samples; update at the sample nearest each one.
    while (j < tl.images && tl.ImageTime(j) <= tl.ImuTime(k + 1) + 1e-9) {
      const Pose T_C_B = (T_B_W * truth[k + 1].T_W_I * T_I_C_true).Inverse();
      std::vector<Eigen::Vector2d> z;
      std::vector<Vec3> X;
      for (const auto& p : X_B) {
        Eigen::Vector2d uv;
        if (!cam.Project(T_C_B * p, &uv)) continue;
        if (uv.x() < 0 || uv.y() < 0 || uv.x() > cam.intrinsics().width || uv.y() > cam.intrinsics().height) continue;
        z.push_back(uv + Eigen::Vector2d(px(rng), px(rng)));
        X.push_back(p);
      }
      if (!z.empty()) ekf.UpdateCorners(cam, X, z);
      if (use_planes) {
        PlaneObservation pc{-T_C_B.R().col(2), T_C_B.R().col(2).dot(T_C_B.t)};
        pc.n = (pc.n + 0.05 * deg * Vec3(unit(rng), unit(rng), unit(rng))).normalized();
        pc.d += 0.001 * unit(rng);
        ekf.UpdatePlanePair(pc, IsotropicPlaneCovariance(pc.n, -pc.d * pc.n, 0.05 * deg, 0.001));
      }
      ++j;
    }
  }
  const double rot_deg = AngleBetween(ekf.T_I_C().q, T_I_C_true.q) * 180 / M_PI;
  const double trans_mm = (ekf.T_I_C().t - T_I_C_true.t).norm() * 1e3;
  const Vec6 e = Minus(T_I_C_true, ekf.T_I_C());
  const Vec6 sigma = ekf.P().block<6, 6>(17, 17).diagonal().cwiseSqrt();
  std::printf("camera-IMU EKF, 12 s: %d updates, %d gated; T_I_C error %.4f deg, %.2f mm; "
              "3-sigma %.4f deg, %.2f mm (largest)\n",
              ekf.updates(), ekf.rejected(), rot_deg, trans_mm, 3 * sigma.head<3>().maxCoeff() / deg,
              3e3 * sigma.tail<3>().maxCoeff());
  const double scan_gated_share =
      use_lidar ? static_cast<double>(ekf.scan_gated()) / std::max(1, ekf.scan_gated() + ekf.scan_updates()) : 0;
  if (!scan_error.expect_consistent) {
    const Vec6 el = Minus(T_I_L_true, ekf.T_I_L());
    const Vec6 sl = ekf.P().block<6, 6>(ExtrinsicEkf::kL, ExtrinsicEkf::kL).diagonal().cwiseSqrt();
    std::printf("  scan-pose updates gated: %d of %d; T_I_L's largest error %.1f sigma\n", ekf.scan_gated(),
                ekf.scan_gated() + ekf.scan_updates(), el.cwiseQuotient(sl).cwiseAbs().maxCoeff());
    return scan_gated_share;
  }
  EXPECT_LT(rot_deg, 0.1);
  EXPECT_LT(trans_mm, 5.0);
  for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(e(i)), 3 * sigma(i)) << "direction " << i;
  EXPECT_GT(ekf.updates(), tl.images * 9 / 10);
  if (use_lidar) {
    const double l_rot = AngleBetween(ekf.T_I_L().q, T_I_L_true.q) * 180 / M_PI;
    const double l_mm = (ekf.T_I_L().t - T_I_L_true.t).norm() * 1e3;
    const Vec6 el = Minus(T_I_L_true, ekf.T_I_L());
    const Vec6 sl = ekf.P().block<6, 6>(ExtrinsicEkf::kL, ExtrinsicEkf::kL).diagonal().cwiseSqrt();
    std::printf("  with LiDAR-IMU: %d scan updates; T_I_L error %.4f deg, %.2f mm; 3-sigma %.4f deg, %.2f mm\n",
                ekf.scan_updates(), l_rot, l_mm, 3 * sl.head<3>().maxCoeff() / deg, 3e3 * sl.tail<3>().maxCoeff());
    if (!scan_error.drift) {  // with drift the bound is the filter's own 3 sigma, below
      EXPECT_LT(l_rot, 0.1);
      EXPECT_LT(l_mm, 10.0);
    }
    for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(el(i)), 3 * sl(i)) << "T_I_L direction " << i;
    EXPECT_GT(ekf.scan_updates(), tl.scans * 9 / 10);
    if (use_planes) {
      std::printf("  with camera-LiDAR planes: %d plane updates\n", ekf.plane_updates());
      EXPECT_GT(ekf.plane_updates(), tl.scans * 8 / 10);
    }
  }
  return scan_gated_share;
}

TEST(ExtrinsicEkf, StructuredCovariancePropagationIsTheDenseProduct) {
  using MatX = ExtrinsicEkf::MatX;
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  auto random = [&](auto m) {
    for (int i = 0; i < m.rows(); ++i)
      for (int j = 0; j < m.cols(); ++j) m(i, j) = g(rng);
    return m;
  };
  for (int trial = 0; trial < 5; ++trial) {
    const MatX A = random(MatX());
    const MatX P0 = A * A.transpose() + MatX::Identity();
    const Mat15 Phi15 = Mat15::Identity() + 0.1 * random(Mat15());
    const Mat15 B = random(Mat15());
    const Mat15 Q15 = 1e-3 * B * B.transpose();
    const Eigen::Matrix<double, 3, 2> Phi_p_g = random(Eigen::Matrix<double, 3, 2>());
    const Eigen::Matrix<double, 3, 2> Phi_v_g = random(Eigen::Matrix<double, 3, 2>());
    MatX Phi = MatX::Identity();
    Phi.topLeftCorner<15, 15>() = Phi15;
    Phi.block<3, 2>(3, ExtrinsicEkf::kG) = Phi_p_g;
    Phi.block<3, 2>(6, ExtrinsicEkf::kG) = Phi_v_g;
    MatX Q = MatX::Zero();
    Q.topLeftCorner<15, 15>() = Q15;
    const MatX dense = Phi * P0 * Phi.transpose() + Q;
    MatX P = P0;
    ExtrinsicEkf::PropagateCovariance(Phi15, Q15, Phi_p_g, Phi_v_g, &P);
    EXPECT_LT((P - dense).cwiseAbs().maxCoeff(), 1e-12 * dense.cwiseAbs().maxCoeff()) << "trial " << trial;
    EXPECT_EQ(P, P.transpose());
  }
}

TEST(ExtrinsicEkf, CameraImuModeConvergesFromNoTranslationGuess) { RunFilter(false); }

TEST(ExtrinsicEkf, CameraAndLidarFamiliesConvergeForBothExtrinsics) { RunFilter(true); }

TEST(ExtrinsicEkf, JointWithTheCameraLidarPlanes) { RunFilter(true, true); }

// A drifting odometry (the scan-to-map matcher's keyframes join the map at
// their own estimated poses): with the drift as a state the filter stays
// consistent and gates nothing; read as independent noise per sweep (the
// paper's form) the truth ends outside 3 sigma or the gate refuses updates.
TEST(ExtrinsicEkf, OdometryDriftAsAStateKeepsTheFilterConsistent) {
  ScanError modelled;
  modelled.drift = true;
  modelled.model_drift = true;
  const double gated_modelled = RunFilter(true, false, modelled);
  ScanError ignored = modelled;
  ignored.model_drift = false;
  ignored.reference = ExtrinsicEkf::ScanReference::kFirstScan;
  ignored.expect_consistent = false;
  const double gated_ignored = RunFilter(true, false, ignored);
  std::printf("drifting odometry: %.1f %% of the scan updates gated with the drift state, %.1f %% without\n",
              100 * gated_modelled, 100 * gated_ignored);
  EXPECT_LT(gated_modelled, 0.02);
  EXPECT_GT(gated_ignored, 0.2);  // the scenario does drift
}

// The same drifting odometry measured from its last keyframe (the default
// ScanReference): the drift the two sweeps share cancels, so without the
// drift state the filter gates few updates and keeps the truth inside 3
// sigma (RunFilter's checks), where from the first sweep it gated over 20 %.
TEST(ExtrinsicEkf, ScanPosesFromTheLastKeyframeLeaveTheDriftOut) {
  ScanError from_keyframe;
  from_keyframe.drift = true;
  from_keyframe.model_drift = false;
  from_keyframe.reference = ExtrinsicEkf::ScanReference::kLastKeyframe;
  const double gated = RunFilter(true, false, from_keyframe);
  std::printf("drifting odometry from the last keyframe: %.1f %% of the scan updates gated\n", 100 * gated);
  EXPECT_LT(gated, 0.05);
  // The default: from the first sweep until the gate refuses one. This
  // odometry drifts from its first sweep, so the drift taken in before the
  // first refusal stays in T_I_L (printed, in sigmas): only the gated share
  // is asserted here.
  from_keyframe.reference = ExtrinsicEkf::ScanReference::kLastKeyframeOnceGated;
  from_keyframe.expect_consistent = false;
  const double gated_once = RunFilter(true, false, from_keyframe);
  std::printf("  from the first sweep until one is gated: %.1f %%\n", 100 * gated_once);
  EXPECT_LT(gated_once, 0.05);
}

}  // namespace
}  // namespace lvicalib
