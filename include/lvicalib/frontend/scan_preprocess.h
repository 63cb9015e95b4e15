// LiDAR scan preparation (DESIGN.md sections 4 and 7): motion compensation to
// the scan's reference time, range limits, voxel downsampling and removal of
// isolated points. Eigen only; no PCL.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "lvicalib/lie.h"
#include "lvicalib/pose_trajectory.h"
#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"

namespace lvicalib {

using PointsL = std::vector<Eigen::Vector3f>;

/// Moves every point of `scan` to the scan's reference time t_k:
///   p_Lk = T_I_L^-1 T_W_I(t_k)^-1 T_W_I(t_p) T_I_L p_Lp,
/// with T_W_I(t) from any trajectory (IMU propagation, EKF, batch, ground
/// truth) and t_p = stamp + dt_ns. `dt_I_L_ns` maps the LiDAR clock to the
/// trajectory's (t_I = t_L + dt_I_L). `extra_v_W` is a velocity added to the
/// trajectory's translation over the sweep, p_W_I(t) += extra_v_W (t - t_k),
/// for orientation-only trajectories (gyro integration) with a velocity
/// estimate from elsewhere. Afterwards every dt_ns is 0. Fails, leaving the
/// scan untouched, when the trajectory does not cover the scan.
Status DeskewScan(const PoseTrajectory& T_W_I, const Pose& T_I_L, LidarScan* scan,
                  int64_t dt_I_L_ns = 0, const Vec3& extra_v_W = Vec3::Zero());

struct ScanFilterOptions {
  double min_range_m = 0.5;
  double max_range_m = 150.0;
  double voxel_m = 0.1;          ///< 0: no downsampling
  int min_points_per_voxel = 1;  ///< voxels with fewer points are dropped
  /// Outlier removal: a downsampled point is kept only if at least this many
  /// other occupied voxels touch its voxel (of the 26 around it). Isolated
  /// returns (dust, rain, multipath, mixed pixels in the air) have none;
  /// a surface sampled at the voxel size has 4 or more. 0: off.
  int min_neighbours = 2;
  /// Threads for the neighbour counts (0: every core); the kept points do
  /// not depend on it.
  int threads = 0;
};

/// Range limits, one point (the centroid) per occupied voxel, then removal
/// of isolated voxels.
PointsL FilterScan(const LidarScan& scan, const ScanFilterOptions& options);

/// Drops points whose voxel (of size voxel_m) has fewer than min_neighbours
/// occupied neighbours among the 26 around it. `threads` (0: every core)
/// does not change the result.
PointsL RemoveIsolatedPoints(const PointsL& points, double voxel_m, int min_neighbours, int threads = 1);

/// The scan's points in L as doubles (for plane fits).
std::vector<Vec3> ScanPointsL(const LidarScan& scan);

/// Voxel-grid centroids of arbitrary points, in the order their voxels are
/// first seen. `threads` (0: every core) does not change the result.
PointsL VoxelDownsample(const PointsL& points, double voxel_m, int min_points_per_voxel = 1, int threads = 1);

}  // namespace lvicalib
