// The configs and ground truth that `lvicalib simulate` writes beside the bag.
#include <cstdio>
#include <fstream>
#include <sstream>

#include "lvicalib/sim/scene.h"
#include "lvicalib/sim/sensors.h"
#include "lvicalib/sim/simulator.h"
#include "lvicalib/units.h"

namespace lvicalib::sim {
namespace {

std::string G(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

std::string List(std::initializer_list<double> v) {
  std::string s = "[";
  for (double x : v) s += (s.size() > 1 ? ", " : "") + G(x);
  return s + "]";
}

std::string Vec(const Vec3& v) { return List({v.x(), v.y(), v.z()}); }

std::string Matrix4(const Pose& T, const std::string& indent) {
  const Eigen::Matrix4d M = T.Matrix();
  std::string s;
  for (int r = 0; r < 4; ++r) {
    s += "\n" + indent + "- " + List({M(r, 0), M(r, 1), M(r, 2), M(r, 3)});
  }
  return s;
}

std::string RpyXyz(const Pose& T) {
  const Vec3 rpy = RpyFromRotation(T.R()) * kDegPerRad;
  return List({rpy.x(), rpy.y(), rpy.z(), T.t.x(), T.t.y(), T.t.z()});
}

std::string Distortion(const PinholeIntrinsics& K) {
  return DistortionModelName(K.distortion);
}

std::string Coeffs(const PinholeIntrinsics& K) {
  return List({K.coeffs[0], K.coeffs[1], K.coeffs[2], K.coeffs[3]});
}

Status WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  out.close();
  if (!out) return Status::Error(path + ": cannot write");
  return Status::Ok();
}

}  // namespace

Status WriteScenarioFiles(const Scenario& s, const std::string& dir, const std::string& suffix) {
  const PinholeIntrinsics& K = s.camera.intrinsics;
  const Scene scene(s);
  const Timeline tl(s);
  std::ostringstream cam;
  cam << "# Written by lvicalib simulate (scenario " << s.name << "). Kalibr camchain format.\n"
      << "# No T_cam_imu: the calibration starts without an initial guess.\n"
      << "cam0:\n  camera_model: pinhole\n  intrinsics: " << List({K.fu, K.fv, K.cu, K.cv})
      << "\n  distortion_model: " << Distortion(K) << "\n  distortion_coeffs: " << Coeffs(K)
      << "\n  resolution: [" << K.width << ", " << K.height << "]\n  rostopic: "
      << s.camera.topic << "\n";
  LVICALIB_RETURN_IF_ERROR(WriteFile(dir + "/camchain.yaml" + suffix, cam.str()));

  std::ostringstream imu;
  imu << "# Written by lvicalib simulate (scenario " << s.name << "). Kalibr imu.yaml format.\n"
      << "accelerometer_noise_density: " << G(s.imu.accelerometer_noise_density)
      << "   # m/s^2/sqrt(Hz)\n"
      << "accelerometer_random_walk: " << G(s.imu.accelerometer_random_walk) << "   # m/s^3/sqrt(Hz)\n"
      << "gyroscope_noise_density: " << G(s.imu.gyroscope_noise_density) << "   # rad/s/sqrt(Hz)\n"
      << "gyroscope_random_walk: " << G(s.imu.gyroscope_random_walk) << "   # rad/s^2/sqrt(Hz)\n"
      << "rostopic: " << s.imu.topic << "\nupdate_rate: " << G(s.imu.rate_hz) << "\n";
  LVICALIB_RETURN_IF_ERROR(WriteFile(dir + "/imu.yaml" + suffix, imu.str()));

  std::ostringstream target;
  if (s.board.IsAprilGrid()) {
    target << "# Written by lvicalib simulate. Kalibr target format.\n"
           << "target_type: 'aprilgrid'\ntagCols: " << s.board.tag_cols << "\ntagRows: " << s.board.tag_rows
           << "\ntagSize: " << G(s.board.tag_size_m) << "\ntagSpacing: " << G(s.board.tag_spacing)
           << "\ncodeOffset: 0\n";
  } else {
    target << "# Written by lvicalib simulate. Kalibr target format; inner corners.\n"
           << "target_type: 'checkerboard'\ntargetCols: " << s.board.cols
           << "\ntargetRows: " << s.board.rows << "\nrowSpacingMeters: " << G(s.board.spacing_m)
           << "\ncolSpacingMeters: " << G(s.board.spacing_m) << "\n";
  }
  LVICALIB_RETURN_IF_ERROR(WriteFile(dir + "/target.yaml" + suffix, target.str()));

  std::ostringstream rig;
  rig << "# Written by lvicalib simulate. lvicalib rig YAML (configs/rig.example.yaml).\n"
      << "camchain: camchain.yaml\nimu: imu.yaml\ntarget: target.yaml\nlidar:\n  topic: "
      << s.lidar.topic << "\n  time_field: auto\n  min_range_m: " << G(s.lidar.min_range_m)
      << "\n  max_range_m: " << G(s.lidar.max_range_m) << "\ngravity_m_s2: " << G(s.gravity_m_s2)
      << "\n# the board's outline in B: [x_min, x_max, y_min, y_max], metres\nboard_extent_m: "
      << List({scene.board_x_min(), scene.board_x_max(), scene.board_y_min(), scene.board_y_max()})
      << "\n";
  LVICALIB_RETURN_IF_ERROR(WriteFile(dir + "/rig.yaml" + suffix, rig.str()));

  const Pose T_I_L = s.T_I_L(), T_I_C = s.T_I_C();
  const Pose T_C_L = T_I_C.Inverse() * T_I_L;
  std::ostringstream gt;
  gt << "# Ground truth of lvicalib simulate, scenario '" << s.name << "', seed " << s.seed << ".\n"
     << "# T_A_B is the pose of frame B in frame A: p_A = T_A_B * p_B (4x4, row-major rows).\n"
     << "# rpy_xyz_A_B: [roll, pitch, yaw] in degrees with R = Rz(yaw) Ry(pitch) Rx(roll),\n"
     << "# then [x, y, z] in metres. Frames: W room (z up), I IMU, L LiDAR, C camera\n"
     << "# (optical: z forward, x right, y down), B board (origin at the first inner corner,\n"
     << "# x along a row of corners, y along a column, z = x cross y, away from the rig).\n"
     << "# Clocks: t_I = t_C + dt_I_C and t_I = t_L + dt_I_L (stamps are on each sensor's clock).\n"
     << "scenario: " << s.name << "\nseed: " << s.seed << "\nduration_s: " << G(s.duration_s)
     << "\nt0_ns: " << tl.t0_ns << "   # stamp of the first IMU sample\n"
     << "T_I_L:" << Matrix4(T_I_L, "  ") << "\nrpy_xyz_I_L: " << RpyXyz(T_I_L) << "\n"
     << "T_I_C:" << Matrix4(T_I_C, "  ") << "\nrpy_xyz_I_C: " << RpyXyz(T_I_C) << "\n"
     << "T_C_L:" << Matrix4(T_C_L, "  ") << "\nrpy_xyz_C_L: " << RpyXyz(T_C_L) << "\n"
     << "dt_I_C_s: " << G(s.camera.dt_I_C_s) << "\ndt_I_L_s: " << G(s.lidar.dt_I_L_s) << "\n"
     << "gravity_W: " << Vec(Vec3(0, 0, -s.gravity_m_s2)) << "   # m/s^2\n"
     << "camera:\n  topic: " << s.camera.topic << "\n  intrinsics: " << List({K.fu, K.fv, K.cu, K.cv})
     << "\n  distortion_model: " << Distortion(K) << "\n  distortion_coeffs: " << Coeffs(K)
     << "\n  resolution: [" << K.width << ", " << K.height << "]\n  rate_hz: " << G(s.camera.rate_hz)
     << "\nimu:\n  topic: " << s.imu.topic << "\n  rate_hz: " << G(s.imu.rate_hz)
     << "\n  gyroscope_noise_density: " << G(s.imu.gyroscope_noise_density)
     << "\n  gyroscope_random_walk: " << G(s.imu.gyroscope_random_walk)
     << "\n  accelerometer_noise_density: " << G(s.imu.accelerometer_noise_density)
     << "\n  accelerometer_random_walk: " << G(s.imu.accelerometer_random_walk)
     << "\n  initial_gyro_bias: " << Vec(s.imu.initial_gyro_bias) << "   # rad/s"
     << "\n  initial_accel_bias: " << Vec(s.imu.initial_accel_bias) << "   # m/s^2"
     << "\nlidar:\n  topic: " << s.lidar.topic << "\n  layout: " << LidarDriverLayoutName(s.lidar.layout)
     << "\n  beams: " << s.lidar.beams << "\n  columns: " << s.lidar.columns
     << "\n  rate_hz: " << G(s.lidar.rate_hz) << "\n  range_noise_m: " << G(s.lidar.range_noise_m)
     << "\n  # Column c fires at stamp + c / (rate_hz * columns), azimuth 2 pi c / columns\n"
     << "  # (counter-clockwise about z_L from x_L); beam 0 is the highest elevation.\n"
     << "board:\n  type: " << s.board.type << "\n  cols: " << s.board.cols << "\n  rows: " << s.board.rows
     << "\n  spacing_m: " << G(s.board.spacing_m) << "\n  tag_cols: " << s.board.tag_cols
     << "\n  tag_rows: " << s.board.tag_rows << "\n  tag_size_m: " << G(s.board.tag_size_m)
     << "\n  tag_spacing: " << G(s.board.tag_spacing) << "\n  margin_m: " << G(s.board.margin_m)
     << "\n  # extent in B: x in [x_min, x_max], y in [y_min, y_max], z = 0\n  extent_m: "
     << List({scene.board_x_min(), scene.board_x_max(), scene.board_y_min(), scene.board_y_max()})
     << "\n  T_W_B:" << Matrix4(scene.T_W_B(), "    ") << "\n";
  LVICALIB_RETURN_IF_ERROR(WriteFile(dir + "/gt.yaml" + suffix, gt.str()));
  return Status::Ok();
}

}  // namespace lvicalib::sim
