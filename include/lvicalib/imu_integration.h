// Strapdown integration of IMU samples on SO(3) x R^3 (DESIGN.md section 2
// IMU model: w_m = w + b_g + n_g, a_m = R_W_I^T (a_W - g_W) + b_a + n_a).
// One step between two samples takes the rate and the acceleration in W as
// linear between the samples.
#pragma once

#include "lvicalib/lie.h"
#include "lvicalib/sensor_data.h"

namespace lvicalib {

struct NavState {
  Pose T_W_I;                  ///< IMU pose in W
  Vec3 v_W = Vec3::Zero();     ///< IMU velocity in W, m/s
};

/// The rotation increment over one step whose bias-corrected rate goes
/// linearly from w_a to w_b over dt seconds, to third order:
///   theta = (w_a + w_b) dt / 2 + (w_a x w_b) dt^2 / 12
/// (the mean rate plus Magnus' commutator term). The one step of every
/// integrator of the project: IntegrateImu, IntegrateGyro and the
/// preintegration (factors/imu_preintegration.cc).
inline Vec3 MagnusRotationStep(const Vec3& w_a, const Vec3& w_b, double dt) {
  return 0.5 * dt * (w_a + w_b) + (dt * dt / 12.0) * w_a.cross(w_b);
}

/// Propagates `x` from sample a to sample b (dt = b.t_ns - a.t_ns).
///   theta = (w_a + w_b) dt / 2 + (w_a x w_b) dt^2 / 12   (bias-corrected rates;
///           the second term is Magnus' commutator for a linear rate),
///   R+ = R Exp(theta),
///   a0 = R (f_a - b_a) + g_W,  a1 = R+ (f_b - b_a) + g_W,
///   v+ = v + (a0 + a1) dt / 2,  p+ = p + v dt + (2 a0 + a1) dt^2 / 6.
NavState IntegrateImu(const NavState& x,
                      const ImuSample& a,
                      const ImuSample& b,
                      const Vec3& g_W,
                      const Vec3& b_g,
                      const Vec3& b_a);

}  // namespace lvicalib

#include <vector>

#include "lvicalib/pose_trajectory.h"
#include "lvicalib/still_detection.h"

namespace lvicalib {

/// Orientation-only propagation from the gyro: R_W_I(t) with W = I at the
/// first sample and zero translation (enough to remove the rotational part
/// of a sweep's motion distortion before any extrinsic or gravity is known).
/// Uses the same rotation step as IntegrateImu. Fails on fewer than 2 samples.
StatusOr<PoseTrajectory> IntegrateGyro(const std::vector<ImuSample>& samples, const Vec3& b_g);

/// Mean gyro rate over the still start (FindStillStart, still_detection.h),
/// as a gyro bias estimate; zero without at least options.min_duration_s of it.
Vec3 GyroBiasFromStillStart(const std::vector<ImuSample>& samples, const StillStartOptions& options);

}  // namespace lvicalib
