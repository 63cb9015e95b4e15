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

/// Uses the samples before the first motion (gyro spread above 0.03 rad/s or
/// specific-force spread above 0.15 m/s^2 over 0.25 s windows); fails, saying
/// so, without at least 0.5 s of stillness.
StatusOr<StillStart> EstimateStillStart(const std::vector<ImuSample>& samples, double gravity_m_s2);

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
