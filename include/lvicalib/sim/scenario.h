// A simulation scenario (configs/sim/*.yaml): the rig, its sensors, the room
// with the board, and the motion. Every key is documented in
// configs/sim/paper_suite.yaml; unknown keys are errors.
//
// Frames: W is the room (z up, gravity g_W = (0, 0, -g)). The rig body frame
// R has its origin at the IMU and, at rest, x pointing horizontally at the
// board centre and z up; sensors are mounted in R (T_R_I is a pure rotation,
// T_R_L and T_R_C full poses; C is the optical frame: z forward, x right,
// y down). Hence T_I_L = T_R_I^-1 T_R_L and T_I_C = T_R_I^-1 T_R_C.
#pragma once

#include <string>
#include <vector>

#include "lvicalib/camera_model.h"
#include "lvicalib/io/pointcloud_encoder.h"
#include "lvicalib/lie.h"
#include "lvicalib/status.h"

namespace lvicalib::sim {

struct ImuSimConfig {
  std::string topic = "/imu/data";
  std::string frame_id = "imu";
  double rate_hz = 400.0;
  double gyroscope_noise_density = 0;      ///< rad/s/sqrt(Hz)
  double gyroscope_random_walk = 0;        ///< rad/s^2/sqrt(Hz)
  double accelerometer_noise_density = 0;  ///< m/s^2/sqrt(Hz)
  double accelerometer_random_walk = 0;    ///< m/s^3/sqrt(Hz)
  Vec3 initial_gyro_bias = Vec3::Zero();   ///< rad/s
  Vec3 initial_accel_bias = Vec3::Zero();  ///< m/s^2
};

struct LidarSimConfig {
  std::string topic = "/os_cloud_node/points";
  std::string frame_id = "os_lidar";
  LidarDriverLayout layout = LidarDriverLayout::kOuster;
  bool organized = true;
  int beams = 128;
  double min_elevation_deg = -22.5, max_elevation_deg = 22.5;
  int columns = 1024;
  double rate_hz = 10.0;
  double range_noise_m = 0.01;  ///< 1-sigma, along the ray
  double dropout = 0.0;         ///< probability that a ray returns nothing
  double min_range_m = 0.3;
  double max_range_m = 100.0;
  /// Offset of the LiDAR clock: stamps are t_I - dt_I_L (t_I = t_L + dt_I_L).
  double dt_I_L_s = 0.0;
};

struct CameraSimConfig {
  std::string topic = "/camera/image_raw";
  std::string frame_id = "camera";
  std::string encoding = "mono8";  ///< "mono8" (sensor_msgs/Image) or "png" (CompressedImage)
  double rate_hz = 30.0;
  PinholeIntrinsics intrinsics;
  double blur_sigma_px = 0.5;
  double noise_sigma = 1.0;  ///< gray levels (0..255)
  int supersampling = 8;     ///< samples per axis in pixels on an edge
  double board_black = 25, board_white = 230, background = 110;  ///< gray levels
  /// Offset of the camera clock: stamps are t_I - dt_I_C (t_I = t_C + dt_I_C).
  double dt_I_C_s = 0.0;
};

struct BoardConfig {
  /// "checkerboard", or "aprilgrid": Kalibr's grid of tag36h11 tags with a
  /// two-bit border and black squares at the tag corners (tag_* below;
  /// cols, rows and spacing_m are then unused).
  std::string type = "checkerboard";
  int tag_cols = 6;
  int tag_rows = 6;
  double tag_size_m = 0.088;   ///< a tag's black square, edge to edge
  double tag_spacing = 0.3;    ///< gap between tags over tag_size_m
  bool IsAprilGrid() const { return type == "aprilgrid"; }
  int cols = 11;               ///< inner corners along the board x axis
  int rows = 8;                ///< inner corners along the board y axis
  double spacing_m = 0.08;     ///< square size
  double margin_m = 0.06;      ///< white border around the squares
  Vec3 center_W = Vec3::Zero();  ///< centre of the board, in the room
  double yaw_deg = 0.0;        ///< the board faces -x of the room rotated by this yaw
  double stand_radius_m = 0.025;  ///< pole under the board
};

struct Box {
  Vec3 min, max;
};
struct Pillar {
  double x, y, radius;
};

struct SceneConfig {
  Box room;  ///< the rig is inside; walls, floor and ceiling are hit from inside
  std::vector<Box> boxes;
  std::vector<Pillar> pillars;  ///< vertical, floor to ceiling
};

struct MotionConfig {
  Vec3 center_W = Vec3::Zero();  ///< mean IMU position
  double static_start_s = 2.0;   ///< still at the start
  double ramp_s = 1.5;           ///< smooth (C2) onset of the motion
  Vec3 translation_amplitude_m = Vec3::Zero();
  Vec3 translation_frequency_hz = Vec3::Zero();
  Vec3 rotation_amplitude_deg = Vec3::Zero();  ///< about the rig axes x, y, z
  Vec3 rotation_frequency_hz = Vec3::Zero();
};

struct Scenario {
  std::string path;
  std::string name;
  uint64_t seed = 1;
  double duration_s = 60.0;
  double start_time_s = 1700000000.0;  ///< stamp of the first IMU sample (Unix time)
  double gravity_m_s2 = 9.81;
  std::string bag_compression = "none";  ///< none, lz4, bz2
  Pose T_R_I, T_R_L, T_R_C;
  ImuSimConfig imu;
  LidarSimConfig lidar;
  CameraSimConfig camera;
  BoardConfig board;
  SceneConfig scene;
  MotionConfig motion;

  Pose T_I_L() const { return T_R_I.Inverse() * T_R_L; }
  Pose T_I_C() const { return T_R_I.Inverse() * T_R_C; }
};

StatusOr<Scenario> LoadScenario(const std::string& path);

}  // namespace lvicalib::sim
