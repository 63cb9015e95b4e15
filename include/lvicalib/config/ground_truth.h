// The simulator's gt.yaml (written by `lvicalib simulate`), read back for
// `--ground-truth` comparisons and the tests: the true extrinsics, clock
// offsets, gravity, initial biases and the board pose; and, when it lies
// beside gt.yaml, gt_trajectory.csv: the true IMU state at every IMU sample,
// for the information bound at the truth (calib/batch_refinement.h).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "lvicalib/lie.h"
#include "lvicalib/status.h"
#include "lvicalib/units.h"

namespace lvicalib {

/// The true IMU state of a simulation at its IMU samples (IMU clock).
struct TruthTrajectory {
  struct State {
    int64_t t_ns = 0;
    Pose T_W_I;  ///< W: the simulation's room frame (GroundTruth::T_W_B places the board in it)
    Vec3 v_W = Vec3::Zero(), b_g = Vec3::Zero(), b_a = Vec3::Zero();
  };
  std::string path;
  std::vector<State> states;  ///< strictly increasing t_ns

  /// The state at t_ns, interpolated between the two samples around it
  /// (Interpolate on the pose, linear on the rest); false outside them.
  bool At(int64_t t_ns, State* out) const;
};

/// gt_trajectory.csv: its header, then t_ns and 16 numbers a line. A
/// malformed line, a non-finite value or a stamp that does not increase is an
/// error naming the file and the line.
StatusOr<TruthTrajectory> LoadTruthTrajectory(const std::string& path);

struct GroundTruth {
  std::string path;
  Pose T_I_L, T_I_C, T_C_L;
  Pose T_W_B;                 ///< the board in the room frame of the simulation
  double dt_I_C_s = 0, dt_I_L_s = 0;
  Vec3 gravity_W = Vec3::Zero();
  Vec3 initial_gyro_bias = Vec3::Zero(), initial_accel_bias = Vec3::Zero();
  /// gt_trajectory.csv of the same folder, if there is one (shared: the
  /// truth is copied into every report).
  std::shared_ptr<const TruthTrajectory> trajectory;
};

/// gt.yaml, and gt_trajectory.csv beside it when that exists (an error in it
/// is an error of the load).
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
