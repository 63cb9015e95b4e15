// Kalibr imu.yaml: rostopic, update_rate and the four noise keys in
// continuous-time units (DESIGN.md section 2). The keys may sit at the top
// level (Kalibr's input format) or under `imu0:` (Kalibr's imu-camchain output).
#pragma once

#include <string>

#include "lvicalib/status.h"

namespace lvicalib {

struct ImuConfig {
  std::string path;
  std::string rostopic;
  double update_rate_hz = 0.0;
  double accelerometer_noise_density = 0.0;  ///< m/s^2/sqrt(Hz)
  double accelerometer_random_walk = 0.0;    ///< m/s^3/sqrt(Hz)
  double gyroscope_noise_density = 0.0;      ///< rad/s/sqrt(Hz)
  double gyroscope_random_walk = 0.0;        ///< rad/s^2/sqrt(Hz)
};

/// Loads and validates an imu.yaml: every value present, finite and positive.
StatusOr<ImuConfig> LoadImuConfig(const std::string& path);

}  // namespace lvicalib
