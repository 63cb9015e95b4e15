// Initialization without a user guess (DESIGN.md section 5): gravity and gyro
// bias from the still start; extrinsic rotations by hand-eye calibration of
// relative rotations (gyro vs camera PnP, gyro vs LiDAR odometry).
#pragma once

#include <vector>

#include "lvicalib/lie.h"
#include "lvicalib/pose_trajectory.h"
#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"

namespace lvicalib {

struct StillStart {
  double duration_s = 0;  ///< length of the still window used
  Vec3 g_I = Vec3::Zero();  ///< gravity in I at rest (magnitude from the rig YAML), m/s^2
  Vec3 b_g = Vec3::Zero();  ///< mean gyro rate over the window, rad/s
  /// R_W_I at the start with W z-up (yaw 0): R_W_I^T (0, 0, -g) = g_I.
  Quat q_W_I;
};

/// What "still" means for an IMU: the spread of its samples at rest.
struct StillStartOptions {
  /// Kalibr densities (rad/s/sqrt(Hz), m/s^2/sqrt(Hz)); at rest a sample's
  /// 1-sigma per axis is density * sqrt(rate). 0: use the fixed spreads.
  double gyroscope_noise_density = 0, accelerometer_noise_density = 0;
  /// A 0.25 s window is still while its total spread (over the 3 axes) is
  /// within spread_sigmas of the noise's: 3 (a window of 25+ samples at rest
  /// stays far below it; motion exceeds it within a few samples).
  double spread_sigmas = 3.0;
  /// Without densities: rad/s and m/s^2 (a tactical IMU at 400 Hz).
  double gyro_spread = 0.03, accel_spread = 0.15;
  /// At rest |mean specific force| must be within this fraction of the rig's
  /// gravity: 0.3 (2.9 m/s^2) admits a consumer MEMS zero-g offset of
  /// +-150 mg on every axis (0.26 g in all), while an accelerometer that
  /// reads zero, or reports g instead of m/s^2, is 90-100 % off.
  double max_gravity_relative_error = 0.3;
};

/// Uses the samples before the first motion (a 0.25 s window whose gyro or
/// specific-force spread exceeds StillStartOptions'); fails, saying so, with
/// the spreads found, without at least 0.5 s of stillness.
StatusOr<StillStart> EstimateStillStart(const std::vector<ImuSample>& samples, double gravity_m_s2,
                                        const StillStartOptions& options = StillStartOptions{});

/// One pair of relative rotations over the same interval: of the IMU
/// (q_Ia_Ib = R_W_Ia^T R_W_Ib) and of the sensor X (q_Xa_Xb).
struct RelativeRotationPair {
  Quat q_Ia_Ib;
  Quat q_Xa_Xb;
};

struct HandEyeResult {
  Quat q_I_X;
  /// Singular values of the axis correlation, largest first: the second and
  /// third near zero mean rotations about fewer than two axes (degenerate).
  Vec3 singular_values = Vec3::Zero();
  double rms_deg = 0;  ///< residual |Log(q_Ia_Ib q_I_X) - Log(q_I_X q_Xa_Xb)| RMS
  int pairs = 0;
};

/// R_I_X from q_Ia_Ib R_I_X = R_I_X q_Xa_Xb: the rotation vectors satisfy
/// Log(q_Ia_Ib) = R_I_X Log(q_Xa_Xb), solved by SVD (Kabsch) over the pairs
/// with angle >= min_angle. Fails when fewer than 3 pairs qualify or the
/// rotations span fewer than two axes (names the ratio).
StatusOr<HandEyeResult> HandEyeRotation(const std::vector<RelativeRotationPair>& pairs,
                                        double min_angle_deg = 2.0);

}  // namespace lvicalib
