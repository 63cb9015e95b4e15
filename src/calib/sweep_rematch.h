// Re-matching the sweeps with the batch's smoothed trajectory (internal to
// lvicalib_calib): the trajectory at IMU rate from the nodes, the sweeps
// deskewed, matched and their board planes found again, and the scan poses
// referred to the previous sweep when the batch asks for it.
#pragma once

#include <vector>

#include "batch_state.h"
#include "lvicalib/calib/batch_refinement.h"
#include "lvicalib/calib/measurement_models.h"
#include "lvicalib/pose_trajectory.h"

namespace lvicalib {

/// The smoothed trajectory at IMU rate: from each node, its state
/// integrated to the next node with its biases.
StatusOr<PoseTrajectory> SmoothedTrajectory(const State& s, const std::vector<TrajectoryNode>& nodes,
                                            const std::vector<ImuSample>& imu);

/// Rewrites scan poses against the first sweep (z = T_L1_Lk, in time order)
/// as poses against the previous one (BatchOptions::scan_pose_reference).
void ReferToPreviousSweep(Observations* obs);

/// Re-deskews and re-matches every sweep with the smoothed trajectory and
/// T_I_L, and re-extracts the board planes, onto the existing nodes; the
/// scan poses get the measurement model's covariance (MeasurementModelOptions;
/// the batch estimates its scale).
/// The map (BatchOptions::rematch_map, in `mode`): the odometry's, built
/// sweep by sweep from its own matches, or the trajectory's, its keyframes
/// placed at T_L1_Lk = T_I_L^-1 T_W_I1^-1 T_W_Ik T_I_L before any match,
/// a keyframe's own points left out of its match. The trajectory's map
/// takes two passes over the sweeps (the map's, then the matches'), each
/// deskewing and filtering them, so that no sweep is held between them;
/// it needs the point-to-plane matcher: with GICP or NDT the odometry's
/// is used.
/// Each sweep's deskew, filter and plane run on `threads` threads, the
/// matches in time order: the result does not depend on the thread count.
StatusOr<Observations> Rematch(const CalibrationData& d, CalibrationMode mode, const State& s,
                               const std::vector<TrajectoryNode>& nodes, int first_scan_node,
                               const MeasurementModelOptions& mm, RematchMap map, int threads,
                               bool progress_on);

}  // namespace lvicalib
