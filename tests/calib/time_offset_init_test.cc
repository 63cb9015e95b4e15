// Clock offsets by rate correlation (calib/time_offset_init.h): a gyro
// orientation of a motion exciting all axes, a sensor whose relative
// rotations are those of the same motion seen through an extrinsic rotation
// and stamped on a shifted clock, with angle noise. The search must find the
// offset to well below one IMU sample, over the whole +-max range, and say
// why when it cannot.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "lvicalib/calib/time_offset_init.h"

namespace lvicalib {
namespace {

constexpr int64_t kT0 = 1700000000000000000;

// R_W_I(t): rotation vector of three incommensurate sinusoids (about 1 rad/s).
Quat Orientation(double t) {
  const Vec3 w(0.6 * std::sin(1.3 * t) + 0.2 * std::sin(3.1 * t), 0.5 * std::sin(0.9 * t + 1.0),
               0.7 * std::sin(1.7 * t + 0.4));
  return ExpQuat<double>(w);
}

PoseTrajectory Gyro(double seconds) {
  std::vector<StampedPose> p;
  for (int k = 0; k <= static_cast<int>(seconds * 400); ++k) {
    const double t = k / 400.0;
    p.push_back({kT0 + SecondsToNs(t), Pose(Orientation(t), Vec3::Zero())});
  }
  return *PoseTrajectory::Create(std::move(p));
}

// Sensor at `rate_hz`, stamped t_S = t_I - dt_I_S, angles with noise.
std::vector<RotationInterval> Sensor(double seconds, double rate_hz, double dt_I_S, double noise_rad,
                                     std::mt19937* rng) {
  std::normal_distribution<double> n(0, noise_rad);
  const Quat q_I_S = ExpQuat<double>(Vec3(0.3, -1.2, 2.0));  // the angle does not depend on it
  std::vector<RotationInterval> out;
  for (double t = 1.0; t + 1.0 / rate_hz < seconds - 1.0; t += 1.0 / rate_hz) {
    const double ta = t, tb = t + 1.0 / rate_hz;  // IMU time of the samples
    const Quat q_Sa_Sb = q_I_S.conjugate() * Orientation(ta).conjugate() * Orientation(tb) * q_I_S;
    out.push_back({kT0 + SecondsToNs(ta - dt_I_S), kT0 + SecondsToNs(tb - dt_I_S),
                   AngleBetween(Quat::Identity(), q_Sa_Sb) + n(*rng)});
  }
  return out;
}

TEST(TimeOffsetInit, FindsOffsetsAcrossTheSearchRange) {
  const PoseTrajectory gyro = Gyro(40.0);
  std::mt19937 rng(5);
  for (double dt : {-0.1, -0.025, 0.0, 0.00731, 0.05, 0.1, 0.2}) {
    // A camera at 10 Hz with board-pose angles good to 0.01 degree.
    const auto iv = Sensor(40.0, 10.0, dt, 0.01 * M_PI / 180, &rng);
    auto e = EstimateTimeOffset(iv, gyro, TimeOffsetSearchOptions{});
    ASSERT_TRUE(e.ok()) << e.status().message();
    std::printf("true %+.3f ms: %s\n", dt * 1e3, e->Describe().c_str());
    EXPECT_NEAR(e->dt_s, dt, 2e-4) << "true " << dt;   // well below one 2.5 ms IMU sample
    EXPECT_LT(std::abs(e->dt_s - dt), 5 * e->sigma_s + 2e-5);  // the sigma is not wildly optimistic
    EXPECT_GT(e->sigma_s, 0.0);
  }
}

TEST(TimeOffsetInit, RefusesWithTheCounts) {
  const PoseTrajectory gyro = Gyro(10.0);
  std::mt19937 rng(6);
  // Intervals too close to the stream's ends for the search range.
  auto few = EstimateTimeOffset(Sensor(10.0, 10.0, 0.0, 0.0, &rng), gyro, TimeOffsetSearchOptions{4.0, 0.002});
  ASSERT_FALSE(few.ok());
  EXPECT_NE(few.status().message().find("inside the IMU stream"), std::string::npos) << few.status().message();
  // A sensor that never turns.
  std::vector<RotationInterval> still;
  for (int k = 0; k < 60; ++k) still.push_back({kT0 + SecondsToNs(2 + 0.1 * k), kT0 + SecondsToNs(2.1 + 0.1 * k), 0.0});
  auto s = EstimateTimeOffset(still, gyro, TimeOffsetSearchOptions{});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("turned through only"), std::string::npos) << s.status().message();
  // Bad options.
  EXPECT_FALSE(EstimateTimeOffset(still, gyro, TimeOffsetSearchOptions{0.1, 0.5}).ok());
}

}  // namespace
}  // namespace lvicalib
