// Initialization without a user guess (DESIGN.md section 5): gravity and gyro
// bias from the still start; extrinsic rotations by hand-eye calibration of
// relative rotations (gyro vs camera PnP, gyro vs LiDAR odometry).
#pragma once

#include <vector>

#include "lvicalib/lie.h"
#include "lvicalib/pose_trajectory.h"
#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"
#include "lvicalib/still_detection.h"

namespace lvicalib {

struct StillStart {
  double duration_s = 0;  ///< length of the still window used
  Vec3 g_I = Vec3::Zero();  ///< gravity in I at rest (magnitude from the rig YAML), m/s^2
  Vec3 b_g = Vec3::Zero();  ///< mean gyro rate over the window, rad/s
  /// R_W_I at the start with W z-up (yaw 0): R_W_I^T (0, 0, -g) = g_I.
  Quat q_W_I;
};

/// Uses the samples before the first motion (FindStillStart,
/// still_detection.h); fails, saying so, with the spreads found, without at
/// least options.min_duration_s of stillness.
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
/// What the hand-eye rotation accepts.
struct HandEyeOptions {
  /// A pair is used when both its rotations turn at least this far, deg:
  /// 2 degrees is 20-40 times a board pose's or a scan match's rotation
  /// noise (0.05-0.1 degree), so each pair's axis is defined.
  double min_angle_deg = 2.0;
  /// The relative rotations must span two axes: the second singular value
  /// of sum a b^T at least this fraction of the first. 1e-2 is a
  /// judgement, not a measured bound: below it the motion about the second
  /// axis is a hundredth of the first's, and the rotation about the normal
  /// of the first axis rests on that hundredth.
  double min_singular_ratio = 1e-2;
  /// Pairs are made of frames or sweeps at least this far apart, s.
  double min_gap_s = 0.3;
};

StatusOr<HandEyeResult> HandEyeRotation(const std::vector<RelativeRotationPair>& pairs,
                                        const HandEyeOptions& options = HandEyeOptions{});

}  // namespace lvicalib
