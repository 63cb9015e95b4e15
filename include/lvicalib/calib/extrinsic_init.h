// Extrinsic rotations without a user guess (DESIGN.md section 5): hand-eye
// calibration of the gyro's relative rotations against the camera's board
// rotations and against LiDAR odometry.
#pragma once

#include <vector>

#include "lvicalib/calib/lidar_odometry.h"
#include "lvicalib/ekf/initialization.h"
#include "lvicalib/frontend/camera_frontend.h"

namespace lvicalib {

/// R_I_C from consecutive accepted frames at least `min_gap_s` apart:
/// q_Ca_Cb = q_Ca_B q_Cb_B^-1 against the gyro's q_Ia_Ib.
StatusOr<HandEyeResult> CameraRotationByHandEye(const std::vector<const CameraFrame*>& frames,
                                                const PoseTrajectory& gyro, double min_gap_s = 0.3);

/// R_I_L from consecutive matched scans at least `min_gap_s` apart.
StatusOr<HandEyeResult> LidarRotationByHandEye(const std::vector<ScanMatch>& matches, const PoseTrajectory& gyro,
                                               double min_gap_s = 0.3);

/// R_I_L from the LiDAR stream up to `options.end_ns`, in two passes: the
/// sweeps as recorded (their motion distortion biases the odometry by up to
/// a few degrees), then deskewed by the gyro with the first estimate.
StatusOr<HandEyeResult> InitializeLidarRotation(SensorSource& source, const std::string& topic,
                                                const TimeFieldSpec& time_field, const PoseTrajectory& gyro,
                                                const LidarOdometryOptions& options);

}  // namespace lvicalib
