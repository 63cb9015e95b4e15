// Random rigs for the study of unseen rigs (tools/study.sh): a seed draws the
// sensors, their mounts, the board and the clocks from wide ranges taken
// from real hardware, into a base scenario's room and motion.
//
// Ranges (each uniform unless said):
//  - IMU: a noise factor f log-uniform in [1, 10] on a tactical (VN-300-like)
//    IMU's densities and random walks (f = 10: a consumer MEMS part); rate
//    400 Hz for f < 3, else 100-200 Hz; initial biases up to 0.01 rad/s and
//    0.2 m/s^2 per axis; mounted at any orientation (uniform on SO(3)).
//  - LiDAR: 16, 32, 64 or 128 rings (16: +-15 deg, VLP-16-like; else
//    +-22.5 deg, OS1-like), Ouster, Velodyne or Hesai layout and time field,
//    10 or 20 Hz, range noise 1-5 cm (VLP-16: 3 cm; OS1: 1.5-5 cm); mounted so
//    that the board's direction lies in its vertical field of view (its
//    middle 40 %) at any azimuth and any roll about that direction; lever arm
//    0-0.5 m in a uniform direction.
//  - Camera: 640x480 to 2448x2048, 10-30 Hz, horizontal field of view
//    55-100 deg, radtan (k1 in [-0.35, 0.05]) or equidistant (fisheye-like)
//    distortion; optical axis within 10 deg of the board direction, any roll
//    about it; lever arm 0-0.5 m.
//  - Board: cols + rows odd (11x8, 9x6, 7x6, 9x8, 7x4 inner corners), square
//    size scaled to the distance (the board spans 18-30 % of it), at 1.5-5 m.
//  - Clocks: dt_I_C and dt_I_L in +-50 ms (USB cameras 5-50 ms late, LiDAR
//    drivers stamping at the start or the end of a sweep).
//  - Duration 30-90 s.
#pragma once

#include <cstdint>
#include <string>

#include "lvicalib/sim/scenario.h"

namespace lvicalib::sim {

/// What the draw chose, in words and numbers, for the study's CSV.
struct RandomRigSummary {
  uint64_t seed = 0;
  double imu_noise_factor = 1, imu_rate_hz = 400;
  int lidar_rings = 0;
  std::string lidar_layout;
  double lidar_rate_hz = 10, lidar_range_noise_m = 0.01;
  int camera_width = 0, camera_height = 0;
  double camera_rate_hz = 30, camera_hfov_deg = 0;
  std::string camera_distortion;
  int board_cols = 0, board_rows = 0;
  double board_spacing_m = 0, board_distance_m = 0;
  double lever_arm_L_m = 0, lever_arm_C_m = 0;
  double dt_I_C_s = 0, dt_I_L_s = 0, duration_s = 0;
  /// key: value lines (YAML)
  std::string Yaml() const;
};

/// The base scenario with a rig drawn from `seed` (above). Deterministic.
Scenario DrawRandomRig(const Scenario& base, uint64_t seed, RandomRigSummary* summary = nullptr);

}  // namespace lvicalib::sim
