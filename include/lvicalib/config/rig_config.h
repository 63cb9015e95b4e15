// The project's own rig YAML: LiDAR topic and per-point time convention,
// local gravity, extrinsic priors with sigmas, solver options, and optional
// paths of the Kalibr files (relative to the rig file). Every key is checked;
// unknown keys are errors (a typo must not silently drop a prior). See
// configs/rig.example.yaml for every key with its unit.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "lvicalib/io/pointcloud_decoder.h"
#include "lvicalib/lie.h"
#include "lvicalib/status.h"

namespace lvicalib {

/// A prior on an extrinsic T_I_X: mean and 1-sigma per tangent direction
/// [rotation (rad, right perturbation); translation (m)].
struct ExtrinsicPrior {
  Pose T_I_X;
  Vec6 sigma = Vec6::Constant(1.0);
};

/// One value of the rig YAML's `estimation:` block, as written: its key
/// below `estimation` ("filter.gate_probability"), its scalar text, and
/// where it is ("rig.yaml: key 'estimation.filter.gate_probability' (line
/// 12)"). The keys and their units are calib/estimation_settings.h's, which
/// checks them (an unknown key is an error there, naming `where`).
struct RigSetting {
  std::string key, value, where;
};

struct SolverConfig {
  int max_iterations = 50;
  int threads = 0;  ///< 0: all cores
  std::string linear_solver = "sparse_normal_cholesky";  ///< or "sparse_schur"
  std::string loss = "huber";                            ///< "huber", "cauchy" or "none"
  double loss_scale_px = 1.0;                            ///< robust-loss scale for pixels
};

struct RigConfig {
  std::string path;
  // Kalibr files, resolved against the rig file's folder; empty if not given.
  std::string camchain_path, imu_path, target_path;
  // LiDAR.
  std::string lidar_topic;
  TimeFieldSpec lidar_time;  ///< auto when not configured
  double lidar_min_range_m = 0.5;
  double lidar_max_range_m = 150.0;
  /// lidar.range_noise_m: the datasheet's 1-sigma range noise, m; unset: the
  /// scan matcher measures the noise on the first sweep.
  std::optional<double> lidar_range_noise_m;
  /// Local gravity magnitude, m/s^2 (9.78 .. 9.83 on Earth).
  double gravity_m_s2 = 9.81;
  std::optional<ExtrinsicPrior> prior_T_I_L, prior_T_I_C;
  /// The board's outline in its frame B (origin at the first inner corner),
  /// [x_min, x_max, y_min, y_max] in metres: what the LiDAR sees of it. Not in
  /// Kalibr's target yaml; needed for the camera-LiDAR residuals.
  std::optional<std::array<double, 4>> board_extent_m;
  SolverConfig solver;
  /// The `estimation:` block: every estimation tunable can be set here
  /// (calib/estimation_settings.h), in file order.
  std::vector<RigSetting> estimation;
};

/// Loads and validates a rig YAML.
StatusOr<RigConfig> LoadRigConfig(const std::string& path);

}  // namespace lvicalib
