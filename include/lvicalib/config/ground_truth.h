// The simulator's gt.yaml (written by `lvicalib simulate`), read back for
// `--ground-truth` comparisons and the tests: the true extrinsics, clock
// offsets, gravity, initial biases and the board pose.
#pragma once

#include <string>

#include "lvicalib/lie.h"
#include "lvicalib/status.h"
#include "lvicalib/units.h"

namespace lvicalib {

struct GroundTruth {
  std::string path;
  Pose T_I_L, T_I_C, T_C_L;
  Pose T_W_B;                 ///< the board in the room frame of the simulation
  double dt_I_C_s = 0, dt_I_L_s = 0;
  Vec3 gravity_W = Vec3::Zero();
  Vec3 initial_gyro_bias = Vec3::Zero(), initial_accel_bias = Vec3::Zero();
};

StatusOr<GroundTruth> LoadGroundTruth(const std::string& path);

/// Error of an estimate against the truth: rotation angle (degrees) of
/// Log(R_true^T R_est) and translation distance (metres).
struct PoseError {
  double rotation_deg = 0;
  double translation_m = 0;
};
inline PoseError ErrorOf(const Pose& estimate, const Pose& truth) {
  return PoseError{AngleBetween(truth.q, estimate.q) * kDegPerRad, (estimate.t - truth.t).norm()};
}

}  // namespace lvicalib
