#include "lvicalib/sim/random_rig.h"

#include <cmath>
#include <random>
#include <sstream>

#include "lvicalib/units.h"

namespace lvicalib::sim {
namespace {


class Draw {
 public:
  explicit Draw(uint64_t seed) : rng_(seed * 0x9E3779B97F4A7C15ull + 0x1234567ull) {}
  double Uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  int Index(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  double LogUniform(double lo, double hi) { return std::exp(Uniform(std::log(lo), std::log(hi))); }
  Vec3 UnitVector() {
    std::normal_distribution<double> n(0, 1);
    Vec3 v(n(rng_), n(rng_), n(rng_));
    return v.norm() > 1e-9 ? v.normalized() : Vec3::UnitX();
  }
  Quat Rotation() {  // uniform on SO(3)
    std::normal_distribution<double> n(0, 1);
    return Quat(n(rng_), n(rng_), n(rng_), n(rng_)).normalized();
  }
  Vec3 LeverArm(double max_m) { return UnitVector() * Uniform(0.0, max_m); }

 private:
  std::mt19937_64 rng_;
};

// R_R_S with the sensor-frame direction v_S mapped onto the rig's x (the
// board's direction at rest), then turned by `roll` about x.
Quat Facing(const Vec3& v_S, double roll) {
  const Quat q0 = Quat::FromTwoVectors(v_S.normalized(), Vec3::UnitX());
  return (ExpQuat<double>(Vec3(roll, 0, 0)) * q0).normalized();
}

}  // namespace

std::string RandomRigSummary::Yaml() const {
  std::ostringstream y;
  y.precision(10);
  y << "# The rig drawn by lvicalib simulate --random-rig (sim/random_rig.h)\n"
    << "seed: " << seed << "\nimu_noise_factor: " << imu_noise_factor << "\nimu_rate_hz: " << imu_rate_hz
    << "\nlidar_rings: " << lidar_rings << "\nlidar_layout: " << lidar_layout << "\nlidar_rate_hz: " << lidar_rate_hz
    << "\nlidar_range_noise_m: " << lidar_range_noise_m << "\ncamera_resolution: [" << camera_width << ", "
    << camera_height << "]\ncamera_rate_hz: " << camera_rate_hz << "\ncamera_hfov_deg: " << camera_hfov_deg
    << "\ncamera_distortion: " << camera_distortion << "\nboard: {cols: " << board_cols << ", rows: " << board_rows
    << ", spacing_m: " << board_spacing_m << ", distance_m: " << board_distance_m << "}\nlever_arm_L_m: "
    << lever_arm_L_m << "\nlever_arm_C_m: " << lever_arm_C_m << "\ndt_I_C_s: " << dt_I_C_s
    << "\ndt_I_L_s: " << dt_I_L_s << "\nduration_s: " << duration_s << "\n";
  return y.str();
}

Scenario DrawRandomRig(const Scenario& base, uint64_t seed, RandomRigSummary* summary) {
  Draw d(seed);
  Scenario s = base;
  s.name = "random_rig_" + std::to_string(seed);
  s.seed = seed;
  RandomRigSummary out;
  out.seed = seed;

  // IMU: tactical to consumer MEMS.
  const double f = d.LogUniform(1.0, 10.0);
  s.imu.gyroscope_noise_density = 1.0e-4 * f;
  s.imu.gyroscope_random_walk = 5.0e-6 * f;
  s.imu.accelerometer_noise_density = 1.4e-3 * f;
  s.imu.accelerometer_random_walk = 5.0e-5 * f;
  s.imu.rate_hz = f < 3.0 ? 400.0 : std::round(d.Uniform(100.0, 200.0));
  for (int i = 0; i < 3; ++i) {
    s.imu.initial_gyro_bias(i) = d.Uniform(-0.01, 0.01);
    s.imu.initial_accel_bias(i) = d.Uniform(-0.2, 0.2);
  }
  out.imu_noise_factor = f;
  out.imu_rate_hz = s.imu.rate_hz;
  const Quat q_R_I = d.Rotation();
  s.T_R_I = Pose(q_R_I, Vec3::Zero());

  // LiDAR.
  static const int kRings[4] = {16, 32, 64, 128};
  const int rings = kRings[d.Index(4)];
  static const LidarDriverLayout kLayouts[3] = {LidarDriverLayout::kOuster, LidarDriverLayout::kVelodyne,
                                                LidarDriverLayout::kHesai};
  s.lidar.layout = kLayouts[d.Index(3)];
  s.lidar.organized = s.lidar.layout == LidarDriverLayout::kOuster;
  s.lidar.frame_id = LidarDriverLayoutName(s.lidar.layout);
  s.lidar.beams = rings;
  const double half_fov = rings == 16 ? 15.0 : 22.5;
  s.lidar.min_elevation_deg = -half_fov;
  s.lidar.max_elevation_deg = half_fov;
  s.lidar.rate_hz = d.Index(2) == 0 ? 10.0 : 20.0;
  const int columns_10hz = rings == 16 ? 1800 : 1024;
  s.lidar.columns = s.lidar.rate_hz > 15 ? columns_10hz / 2 : columns_10hz;
  s.lidar.range_noise_m = d.Uniform(0.01, 0.05);
  s.lidar.dt_I_L_s = d.Uniform(-0.05, 0.05);
  // The board's direction in L at an elevation inside the middle 40 % of the
  // field of view, any azimuth; any roll about it.
  const double el = d.Uniform(-0.4, 0.4) * half_fov * kRadPerDeg, az = d.Uniform(-M_PI, M_PI);
  const Vec3 board_L(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  const Vec3 lever_L = d.LeverArm(0.5);
  s.T_R_L = Pose(Facing(board_L, d.Uniform(-M_PI, M_PI)), q_R_I * lever_L);
  out.lidar_rings = rings;
  out.lidar_layout = s.lidar.frame_id;
  out.lidar_rate_hz = s.lidar.rate_hz;
  out.lidar_range_noise_m = s.lidar.range_noise_m;
  out.lever_arm_L_m = lever_L.norm();
  out.dt_I_L_s = s.lidar.dt_I_L_s;

  // Camera.
  static const int kRes[6][2] = {{640, 480}, {1280, 720}, {1280, 1024}, {1600, 1200}, {1920, 1200}, {2448, 2048}};
  const int r = d.Index(6);
  PinholeIntrinsics& K = s.camera.intrinsics;
  K.width = kRes[r][0];
  K.height = kRes[r][1];
  const double hfov = d.Uniform(55.0, 100.0);
  K.fu = 0.5 * K.width / std::tan(0.5 * hfov * kRadPerDeg);
  K.fv = K.fu * d.Uniform(0.995, 1.005);
  K.cu = 0.5 * K.width + d.Uniform(-0.02, 0.02) * K.width;
  K.cv = 0.5 * K.height + d.Uniform(-0.02, 0.02) * K.height;
  if (d.Index(2) == 0) {
    K.distortion = DistortionModel::kRadTan;
    K.coeffs = {d.Uniform(-0.35, 0.05), d.Uniform(0.0, 0.12), d.Uniform(-1e-3, 1e-3), d.Uniform(-1e-3, 1e-3)};
  } else {
    K.distortion = DistortionModel::kEquidistant;
    K.coeffs = {d.Uniform(-0.05, 0.05), d.Uniform(-0.02, 0.02), d.Uniform(-0.005, 0.005), d.Uniform(-0.002, 0.002)};
  }
  K.radtan_k3 = 0;
  s.camera.rate_hz = std::round(d.Uniform(10.0, 30.0));
  s.camera.dt_I_C_s = d.Uniform(-0.05, 0.05);
  // Optical axis (z of C) within 10 deg of the board's direction, any roll.
  const double tilt_dir = d.Uniform(-M_PI, M_PI);
  const Vec3 axis_C =
      (Vec3::UnitZ() + std::tan(d.Uniform(0, 10) * kRadPerDeg) * Vec3(std::cos(tilt_dir), std::sin(tilt_dir), 0))
          .normalized();
  const Vec3 lever_C = d.LeverArm(0.5);
  s.T_R_C = Pose(Facing(axis_C, d.Uniform(-M_PI, M_PI)), q_R_I * lever_C);
  out.camera_width = K.width;
  out.camera_height = K.height;
  out.camera_rate_hz = s.camera.rate_hz;
  out.camera_hfov_deg = hfov;
  out.camera_distortion = DistortionModelName(K.distortion);
  out.lever_arm_C_m = lever_C.norm();
  out.dt_I_C_s = s.camera.dt_I_C_s;

  // Board: cols + rows odd, spanning 18-30 % of its distance.
  static const int kBoards[5][2] = {{11, 8}, {9, 6}, {7, 6}, {9, 8}, {7, 4}};
  const int b = d.Index(5);
  s.board.cols = kBoards[b][0];
  s.board.rows = kBoards[b][1];
  const double dist = d.Uniform(1.5, 5.0);
  s.board.spacing_m = d.Uniform(0.18, 0.30) * dist / (s.board.cols + 1);
  s.board.margin_m = 0.75 * s.board.spacing_m;
  s.board.center_W = s.motion.center_W + Vec3(dist, 0.0, 0.1);
  s.board.yaw_deg = 0.0;
  out.board_cols = s.board.cols;
  out.board_rows = s.board.rows;
  out.board_spacing_m = s.board.spacing_m;
  out.board_distance_m = dist;

  s.duration_s = std::round(d.Uniform(30.0, 90.0));
  out.duration_s = s.duration_s;
  if (summary) *summary = out;
  return s;
}

}  // namespace lvicalib::sim
