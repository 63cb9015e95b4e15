// Extrinsic rotations without a user guess (DESIGN.md section 5): hand-eye
// calibration of the gyro's relative rotations against the camera's board
// rotations and against LiDAR odometry.
#pragma once

#include <vector>

#include <optional>

#include "lvicalib/calib/lidar_odometry.h"
#include "lvicalib/calib/time_offset_init.h"
#include "lvicalib/ekf/initialization.h"
#include "lvicalib/frontend/camera_frontend.h"

namespace lvicalib {

/// R_I_C from consecutive accepted frames at least options.min_gap_s apart:
/// q_Ca_Cb = q_Ca_B q_Cb_B^-1 against the gyro's q_Ia_Ib, the gyro read at
/// the frames' stamps plus `dt_I_C_s` (t_I = t_C + dt_I_C).
StatusOr<HandEyeResult> CameraRotationByHandEye(const std::vector<const CameraFrame*>& frames,
                                                const PoseTrajectory& gyro, double dt_I_C_s = 0.0,
                                                const HandEyeOptions& options = HandEyeOptions{});

/// R_I_L from consecutive matched scans at least options.min_gap_s apart, the gyro
/// read at the scans' stamps plus `dt_I_L_s`.
StatusOr<HandEyeResult> LidarRotationByHandEye(const std::vector<ScanMatch>& matches, const PoseTrajectory& gyro,
                                               double dt_I_L_s = 0.0, const HandEyeOptions& options = HandEyeOptions{});

/// The rotation angles of consecutive accepted frames (board poses) and of
/// consecutive matched sweeps, at most `max_gap_s` apart, for the clock
/// offset search (calib/time_offset_init.h).
std::vector<RotationInterval> CameraRotationIntervals(const std::vector<const CameraFrame*>& frames,
                                                      double max_gap_s = 0.25);
/// The LiDAR's intervals run between the times its poses hold: the stamps
/// plus LidarOdometry::pose_time_offset_ns.
std::vector<RotationInterval> LidarRotationIntervals(const LidarOdometry& odometry, double max_gap_s = 0.25);

struct LidarInitialization {
  HandEyeResult rotation;           ///< R_I_L
  TimeOffsetEstimate offset;        ///< dt_I_L (its prior when fixed)
  bool offset_estimated = false;
  double point_noise_m = 0;         ///< sigma_n of the deskewed pass's matcher
  double median_residual_m = 0;     ///< its median point-to-plane RMS
};

/// R_I_L and dt_I_L from the LiDAR stream up to `options.end_ns`, in two
/// passes: the sweeps as recorded (their motion distortion biases the
/// odometry by up to a few degrees), then deskewed by the gyro with the
/// first estimates. After each pass dt_I_L is searched by rate correlation,
/// unless `fixed_dt_I_L_s` holds it.
StatusOr<LidarInitialization> InitializeLidarRotation(SensorSource& source, const std::string& topic,
                                                      const TimeFieldSpec& time_field, const PoseTrajectory& gyro,
                                                      const LidarOdometryOptions& options,
                                                      const TimeOffsetSearchOptions& search,
                                                      std::optional<double> fixed_dt_I_L_s,
                                                      const HandEyeOptions& hand_eye = HandEyeOptions{});

}  // namespace lvicalib
