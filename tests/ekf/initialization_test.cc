// Initialization from simulated data: gravity and gyro bias from the still
// start, R_I_C and R_I_L by hand-eye from the gyro and the sensors' relative
// rotations; the low-excitation scenario must be refused as degenerate.
#include <random>

#include <gtest/gtest.h>

#include "lvicalib/ekf/initialization.h"
#include "lvicalib/imu_integration.h"
#include "lvicalib/sim/sensors.h"

namespace lvicalib {
namespace {

const std::string kConfigs = std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/";

struct Data {
  sim::Scenario s;
  std::vector<ImuSample> imu;
  std::vector<sim::RigState> truth;
};

Data Simulate(const std::string& name, double duration) {
  Data d;
  d.s = *sim::LoadScenario(kConfigs + name + ".yaml");
  d.s.duration_s = duration;
  const sim::Timeline tl(d.s);
  const sim::RigMotion motion(d.s);
  sim::ImuSimulator imu(d.s, tl, motion);
  for (int k = 0; k < tl.imu_samples; ++k) {
    sim::RigState x;
    d.imu.push_back(imu.Next(&x));
    d.truth.push_back(x);
  }
  return d;
}

/// Relative rotations over 0.3 s windows: the gyro's, and the sensor's from
/// its true pose disturbed by `noise_deg` (a PnP or scan-matching error).
std::vector<RelativeRotationPair> Pairs(const Data& d, const PoseTrajectory& gyro, const Pose& T_I_X,
                                        double noise_deg) {
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0, noise_deg * M_PI / 180);
  std::vector<RelativeRotationPair> out;
  for (size_t k = 1200; k + 120 < d.imu.size(); k += 120) {
    const size_t a = k, b = k + 120;
    const Quat q_Ia_Ib = gyro.At(d.imu[a].t_ns).q.conjugate() * gyro.At(d.imu[b].t_ns).q;
    auto noisy = [&](const Quat& q) { return q * ExpQuat<double>(Vec3(n(rng), n(rng), n(rng))); };
    const Quat q_W_Xa = noisy((d.truth[a].T_W_I * T_I_X).q), q_W_Xb = noisy((d.truth[b].T_W_I * T_I_X).q);
    out.push_back({q_Ia_Ib, q_W_Xa.conjugate() * q_W_Xb});
  }
  return out;
}

TEST(Initialization, GravityAndGyroBiasFromTheStillStart) {
  const Data d = Simulate("paper_suite", 10.0);
  auto still = EstimateStillStart(d.imu, d.s.gravity_m_s2);
  ASSERT_TRUE(still.ok()) << still.status().message();
  EXPECT_GT(still->duration_s, 1.5);
  EXPECT_LT(still->duration_s, 2.3);
  const Vec3 g_I_true = d.truth[0].T_W_I.q.conjugate() * Vec3(0, 0, -d.s.gravity_m_s2);
  const double angle = std::acos(std::min(1.0, g_I_true.normalized().dot(still->g_I.normalized()))) * 180 / M_PI;
  std::printf("still start %.2f s: gravity direction %.3f deg off, gyro bias %.2e rad/s off\n", still->duration_s,
              angle, (still->b_g - d.s.imu.initial_gyro_bias).norm());
  // The accelerometer bias (0.1 m/s^2) tilts the apparent gravity by ~0.6 degree.
  EXPECT_LT(angle, 1.0);
  // White gyro noise averaged over 800 samples: ~7e-5 rad/s per axis.
  EXPECT_LT((still->b_g - d.s.imu.initial_gyro_bias).norm(), 3e-4);
  // R_W_I maps the measured gravity to -z.
  EXPECT_LT((still->q_W_I * still->g_I - Vec3(0, 0, -d.s.gravity_m_s2)).norm(), 1e-9);
}

TEST(Initialization, HandEyeRotationsOfCameraAndLidar) {
  const Data d = Simulate("paper_suite", 30.0);
  auto still = EstimateStillStart(d.imu, d.s.gravity_m_s2);
  ASSERT_TRUE(still.ok());
  auto gyro = IntegrateGyro(d.imu, still->b_g);
  ASSERT_TRUE(gyro.ok());
  for (const auto& [name, T_I_X] : {std::pair<std::string, Pose>{"camera", d.s.T_I_C()}, {"lidar", d.s.T_I_L()}}) {
    auto he = HandEyeRotation(Pairs(d, *gyro, T_I_X, 0.05));
    ASSERT_TRUE(he.ok()) << he.status().message();
    const double err = AngleBetween(he->q_I_X, T_I_X.q) * 180 / M_PI;
    std::printf("hand-eye %s: %d pairs, error %.3f deg, residual RMS %.3f deg\n", name.c_str(), he->pairs, err,
                he->rms_deg);
    EXPECT_LT(err, 0.2) << name;  // no user guess: within the EKF's reach
  }
}

TEST(Initialization, LowExcitationIsDegenerate) {
  const Data d = Simulate("low_excitation", 20.0);
  auto still = EstimateStillStart(d.imu, d.s.gravity_m_s2);
  ASSERT_TRUE(still.ok());
  auto gyro = IntegrateGyro(d.imu, still->b_g);
  auto he = HandEyeRotation(Pairs(d, *gyro, d.s.T_I_C(), 0.05));
  ASSERT_FALSE(he.ok());
  EXPECT_NE(he.status().message().find("degenerate"), std::string::npos) << he.status().message();
}

TEST(Initialization, NoStillStartIsReported) {
  Data d = Simulate("paper_suite", 6.0);
  d.imu.erase(d.imu.begin(), d.imu.begin() + 1400);  // start in motion
  auto still = EstimateStillStart(d.imu, d.s.gravity_m_s2);
  ASSERT_FALSE(still.ok());
  EXPECT_NE(still.status().message().find("no still start"), std::string::npos);
}

TEST(Initialization, AnAccelerometerThatReadsZeroOrGIsRefused) {
  // The outside probe: an all-zero accelerometer calibrated with exit 0 and
  // results 0.4-0.76 m off.
  Data d = Simulate("paper_suite", 6.0);
  std::vector<ImuSample> zero = d.imu, in_g = d.imu;
  for (auto& s : zero) s.accel_I.setZero();
  for (auto& s : in_g) s.accel_I /= d.s.gravity_m_s2;
  auto z = EstimateStillStart(zero, d.s.gravity_m_s2);
  ASSERT_FALSE(z.ok());
  EXPECT_NE(z.status().message().find("the accelerometer is all zero"), std::string::npos)
      << z.status().message();
  auto g = EstimateStillStart(in_g, d.s.gravity_m_s2);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.status().message().find("looks like g, not m/s^2"), std::string::npos)
      << g.status().message();
  // A consumer MEMS offset of 150 mg on every axis still initialises.
  std::vector<ImuSample> offset = d.imu;
  for (auto& s : offset) s.accel_I += Vec3::Constant(0.15 * 9.81);
  EXPECT_TRUE(EstimateStillStart(offset, d.s.gravity_m_s2).ok());
}

}  // namespace
}  // namespace lvicalib
