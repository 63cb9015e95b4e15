// The EKF's IMU covariance propagation against Monte Carlo over the
// simulator's IMU noise, and its positive definiteness over a long run.
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "lvicalib/ekf/imu_propagation.h"
#include "lvicalib/sim/sensors.h"

namespace lvicalib {
namespace {

const std::string kConfigs = std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/";

ImuNoise NoiseOf(const sim::Scenario& s) {
  return ImuNoise{s.imu.gyroscope_noise_density, s.imu.gyroscope_random_walk,
                  s.imu.accelerometer_noise_density, s.imu.accelerometer_random_walk};
}

TEST(ImuPropagation, CovarianceMatchesMonteCarlo) {
  auto s = sim::LoadScenario(kConfigs + "paper_suite.yaml");
  ASSERT_TRUE(s.ok());
  // Noise 20x the VN-300's so the errors dominate the integrator's own.
  s->imu.gyroscope_noise_density *= 20;
  s->imu.accelerometer_noise_density *= 20;
  s->imu.gyroscope_random_walk *= 20;
  s->imu.accelerometer_random_walk *= 20;
  s->duration_s = 6.0;
  const sim::Timeline tl(*s);
  const sim::RigMotion motion(*s);
  const Vec3 g_W(0, 0, -s->gravity_m_s2);
  const int start = 1200, steps = 800;  // 2 s of motion from t = 3 s
  const int runs = 300;
  Eigen::Matrix<double, 9, 9> emp = Eigen::Matrix<double, 9, 9>::Zero();
  Mat15 P = Mat15::Zero();
  for (int run = 0; run < runs; ++run) {
    sim::Scenario si = *s;
    si.seed = 1000 + run;
    sim::ImuSimulator imu(si, tl, motion);
    std::vector<ImuSample> m;
    std::vector<sim::RigState> truth;
    std::vector<Vec3> bg, ba;
    for (int k = 0; k <= start + steps; ++k) {
      sim::RigState x;
      Vec3 g, a;
      m.push_back(imu.Next(&x, &g, &a));
      truth.push_back(x);
      bg.push_back(g);
      ba.push_back(a);
    }
    ImuState st;
    st.nav = NavState{truth[start].T_W_I, truth[start].v_W};
    st.b_g = bg[start];
    st.b_a = ba[start];
    Mat15 Pk = Mat15::Zero();
    for (int k = start; k < start + steps; ++k) {
      Mat15 Phi, Q;
      PropagateImu(m[k], m[k + 1], g_W, NoiseOf(si), &st, &Phi, &Q);
      Pk = Phi * Pk * Phi.transpose() + Q;
    }
    if (run == 0) P = Pk;
    const sim::RigState& x = truth[start + steps];
    Eigen::Matrix<double, 9, 1> e;
    e.segment<3>(0) = LogQuat<double>(st.nav.T_W_I.q.conjugate() * x.T_W_I.q);  // true = est Exp(e)
    e.segment<3>(3) = x.T_W_I.t - st.nav.T_W_I.t;
    e.segment<3>(6) = x.v_W - st.nav.v_W;
    emp += e * e.transpose() / runs;
  }
  // Compare standard deviations per axis of rotation, position, velocity.
  for (int i = 0; i < 9; ++i) {
    const double sd_pred = std::sqrt(P(i, i)), sd_mc = std::sqrt(emp(i, i));
    EXPECT_NEAR(sd_mc / sd_pred, 1.0, 0.25) << "state " << i << ": predicted " << sd_pred << ", Monte Carlo " << sd_mc;
  }
  std::printf("2 s propagation, 300 runs: rotation sd %.3g vs %.3g rad, position sd %.3g vs %.3g m, "
              "velocity sd %.3g vs %.3g m/s (predicted vs Monte Carlo, x axis)\n",
              std::sqrt(P(0, 0)), std::sqrt(emp(0, 0)), std::sqrt(P(3, 3)), std::sqrt(emp(3, 3)),
              std::sqrt(P(6, 6)), std::sqrt(emp(6, 6)));
}

TEST(ImuPropagation, CovarianceStaysSymmetricPositiveDefiniteOverALongRun) {
  auto s = sim::LoadScenario(kConfigs + "paper_suite.yaml");
  ASSERT_TRUE(s.ok());
  const sim::Timeline tl(*s);
  const sim::RigMotion motion(*s);
  sim::ImuSimulator imu(*s, tl, motion);
  sim::RigState x0;
  ImuSample prev = imu.Next(&x0);
  ImuState st;
  st.nav = NavState{x0.T_W_I, x0.v_W};
  Mat15 P = Mat15::Identity() * 1e-6;
  for (int k = 1; k < tl.imu_samples; ++k) {  // 60 s at 400 Hz
    const ImuSample m = imu.Next();
    Mat15 Phi, Q;
    PropagateImu(prev, m, Vec3(0, 0, -s->gravity_m_s2), NoiseOf(*s), &st, &Phi, &Q);
    P = Phi * P * Phi.transpose() + Q;
    P = 0.5 * (P + P.transpose());
    prev = m;
  }
  Eigen::SelfAdjointEigenSolver<Mat15> es(P);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  EXPECT_TRUE(P.allFinite());
}

}  // namespace
}  // namespace lvicalib
