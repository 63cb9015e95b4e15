// Kalibr camchain.yaml (https://github.com/ethz-asl/kalibr/wiki/yaml-formats):
// cam0..camN with camera_model, intrinsics, distortion_model,
// distortion_coeffs, resolution, rostopic and optionally T_cam_imu and
// timeshift_cam_imu.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "lvicalib/camera_model.h"
#include "lvicalib/lie.h"
#include "lvicalib/status.h"

namespace lvicalib {

struct CameraConfig {
  std::string name;      ///< "cam0"
  std::string rostopic;  ///< image topic (its /compressed sibling is accepted too)
  PinholeIntrinsics intrinsics;
  /// Kalibr's T_cam_imu = T_C_I (p_C = T_C_I * p_I), used as a prior if given.
  std::optional<Pose> T_C_I;
  /// Kalibr's timeshift_cam_imu, seconds: t_imu = t_cam + timeshift_cam_imu.
  double timeshift_cam_imu_s = 0.0;
  bool has_timeshift = false;  ///< the key was in the file (it becomes the dt_I_C prior)
};

struct CameraChain {
  std::string path;
  std::vector<CameraConfig> cameras;  ///< cam0, cam1, ... in order
};

/// Loads and validates a camchain.yaml. Errors name the file and the key.
StatusOr<CameraChain> LoadCameraChain(const std::string& path);

}  // namespace lvicalib
