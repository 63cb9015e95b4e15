// Kalibr camchain.yaml (https://github.com/ethz-asl/kalibr/wiki/yaml-formats):
// cam0..camN with camera_model, intrinsics, distortion_model,
// distortion_coeffs, resolution, rostopic and optionally T_cam_imu and
// timeshift_cam_imu.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "lvicalib/lie.h"
#include "lvicalib/status.h"

namespace lvicalib {

enum class DistortionModel {
  kNone,
  kRadTan,       ///< k1, k2, p1, p2 (OpenCV's plumb bob with k3 = 0)
  kEquidistant,  ///< k1..k4 (Kannala-Brandt, OpenCV fisheye)
};
std::string DistortionModelName(DistortionModel model);

/// Pinhole intrinsics in pixels.
struct PinholeIntrinsics {
  double fu = 0, fv = 0;  ///< focal lengths, px
  double cu = 0, cv = 0;  ///< principal point, px
  DistortionModel distortion = DistortionModel::kNone;
  std::array<double, 4> coeffs = {0, 0, 0, 0};
  int width = 0, height = 0;  ///< px
};

struct CameraConfig {
  std::string name;      ///< "cam0"
  std::string rostopic;  ///< image topic (its /compressed sibling is accepted too)
  PinholeIntrinsics intrinsics;
  /// Kalibr's T_cam_imu = T_C_I (p_C = T_C_I * p_I), used as a prior if given.
  std::optional<Pose> T_C_I;
  /// Kalibr's timeshift_cam_imu, seconds: t_imu = t_cam + timeshift_cam_imu.
  double timeshift_cam_imu_s = 0.0;
};

struct CameraChain {
  std::string path;
  std::vector<CameraConfig> cameras;  ///< cam0, cam1, ... in order
};

/// Loads and validates a camchain.yaml. Errors name the file and the key.
StatusOr<CameraChain> LoadCameraChain(const std::string& path);

}  // namespace lvicalib
