// Scan-to-map matching in the first scan's frame L1 (DESIGN.md section 7);
// PCL's GICP and NDT are available behind this header for comparison. Each scan (already motion-compensated and
// downsampled) is aligned to a voxelised map of the keyframes so far,
// starting from a predicted T_L1_Lk (from a trajectory, else constant
// velocity). A match is refused, not fed on, when it did not converge, its
// fitness is poor, or it jumps away from the prediction.
//
// Information of a match: the point-to-plane Gauss-Newton Hessian at the
// solution, in the tangent of T_L1_Lk (right perturbation, [rotation;
// translation], lie.h): with residuals r_i = n_i^T (R p_i + t - q_i) to the
// map's local planes, J_i = [-n_i^T R [p_i]x, n_i^T] and
// information = sum J_i^T J_i / sigma^2, sigma^2 the mean r_i^2 (floored at
// the point noise squared). A loose, optimistic estimate: the residual
// correlations of a structured scene are ignored.
//
// Noise (point-to-plane): every threshold that a LiDAR's range noise moves
// is in units of sigma_n, the 1-sigma distance of one point from its
// surface along the surface normal: taken from the rig's
// lidar.range_noise_m (an upper bound: the range error projects onto the
// normal by the cosine of the incidence), or measured on the first sweep as
// the median thickness sqrt(lambda_min) of the flattest third of its plane
// cells (ranked by lambda_min / lambda_mid; a plane cell's thickness is the
// noise, whatever the cell size). Measured on the simulator (32-ring Ouster
// layout): 1 cm range noise gives sigma_n = 5.1 mm, 3 cm 17 mm, 5 cm 29 mm.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "lvicalib/frontend/scan_preprocess.h"

namespace lvicalib {

enum class MatcherKind {
  /// The project's: Gauss-Newton on point-to-plane residuals against a map
  /// of voxel planes (hash lookup, no kd-tree). The default: measured on the
  /// simulator it is as accurate as PCL's GICP at a small fraction of the
  /// time (see tests/frontend/lidar_frontend_test.cc).
  kPointToPlane,
  kGicp,  ///< pcl::GeneralizedIterativeClosestPoint
  kNdt,   ///< pcl::NormalDistributionsTransform
};
std::string MatcherKindName(MatcherKind k);

struct ScanMatcherOptions {
  MatcherKind kind = MatcherKind::kPointToPlane;
  double plane_cell_m = 0.3;           ///< voxel-plane map cell (point-to-plane)
  /// Point-to-plane: the matched share of a sweep must reach this fraction
  /// of the first sweep's share of points in plane cells of its own map (the
  /// most the scene and the noise allow; measured: 62 % at 1 cm, 49 % at
  /// 3 cm, 21 % at 5 cm on the 32-ring suite).
  double min_inlier_fraction = 0.5;
  double map_voxel_m = 0.1;            ///< GICP / NDT map
  double max_correspondence_m = 0.5;   ///< GICP
  double ndt_resolution_m = 0.5;       ///< NDT cell size
  int max_iterations = 40;
  double keyframe_distance_m = 0.15;   ///< a scan becomes a keyframe past this motion
  double keyframe_angle_deg = 5.0;
  /// Point-to-plane: mean squared plane residual of the inliers; GICP/NDT:
  /// PCL's fitness score (mean squared point distance).
  double max_fitness_m2 = 0.0;
  /// Point-to-plane noise sigma_n, m; 0: measured on the first sweep (above).
  double point_noise_m = 0.0;
  /// A cell is a plane when lambda_min < flat_ratio lambda_mid (scale-free:
  /// 20 times more extended than thick), or when its thickness is within
  /// flat_thickness_sigmas sigma_n (the noise explains it) and the cell is at
  /// least min_extent_ratio times more extended than thick (a defined normal).
  double flat_ratio = 0.05;
  /// Plane cells are at least this many sigma_n wide (17: a plane's
  /// in-plane spread, cell / sqrt(12), is then 5 times its thickness, so its
  /// normal is defined); plane_cell_m is the smallest size.
  double min_cell_sigmas = 17.0;
  double flat_thickness_sigmas = 2.0;
  double min_extent_ratio = 3.0;
  /// Residual gate, iteration by iteration: the prediction's error schedule
  /// (the first iterations absorb up to 0.5 m of prediction error, the rest
  /// 0.1 m), never below gate_sigmas sigma_n (5: a Gaussian point is gated
  /// out once in 1.7 million).
  double gate_sigmas = 5.0;
  /// Huber's scale in sigma_n (3: 99 % efficient on Gaussian residuals,
  /// edges and clutter down-weighted).
  double huber_sigmas = 3.0;
  /// Point-to-plane fitness limit: max_fitness_sigmas^2 times the larger of
  /// sigma_n^2 and the first converged match's mean squared residual (map
  /// noise, deskew residue and in-cell curvature add to the point noise: on
  /// a dense 128-ring sweep the flattest cells' thickness was 2.1 mm and the
  /// matches' residual 6.4 mm RMS), plus max_fitness_m2 (an allowance for
  /// what is not noise, e.g. the motion smear of sweeps matched as recorded).
  double max_fitness_sigmas = 3.0;
  /// Smallest number of inliers a point-to-plane solve needs (6 DoF with a
  /// margin for outliers among them).
  int min_inliers = 30;
  double max_point_fitness_m2 = 0.05;  ///< GICP / NDT (sparse rings inflate it)
  double max_jump_m = 0.3;             ///< from the prediction
  double max_jump_deg = 10.0;
  /// Point-to-plane: threads over a sweep's points (0: every core). The sums
  /// go through a fixed number of shares, so the match does not depend on it.
  int threads = 0;
};

/// Options for a LiDAR of this scan's density: with fewer than 24 rings
/// (VLP-16-like), 0.3 m cells rarely hold two rings, so most cells are lines,
/// not planes, and sweeps are refused; 1 m cells and a 0.3 inlier share
/// match all 299 sweeps of the simulated VLP-16 (measured; at 0.3 m, 24).
ScanMatcherOptions MatcherOptionsFor(const LidarScan& scan, ScanMatcherOptions base = ScanMatcherOptions{});

/// The keyframe rule: a sweep at T_L1_Lk becomes a keyframe when it moved
/// past keyframe_distance_m or keyframe_angle_deg from the last one at
/// T_L1_Lkf. The odometry and the batch's trajectory map share it.
bool PastKeyframe(const ScanMatcherOptions& o, const Pose& T_L1_Lkf, const Pose& T_L1_Lk);

struct ScanMatch {
  int64_t stamp_ns = 0;
  Pose T_L1_Lk;
  double fitness_m2 = 0.0;
  bool converged = false;
  bool accepted = false;
  std::string reason;  ///< why a match was refused
  Mat6 information = Mat6::Zero();
  double residual_rms_m = 0.0;
  double inlier_fraction = 0.0;
  /// The sweep joined the map as a keyframe, at T_L1_Lk: the map's error
  /// (the odometry's drift) takes a step of about this match's own error.
  bool keyframe = false;
};

class ScanToMapMatcher {
 public:
  explicit ScanToMapMatcher(const ScanMatcherOptions& options);
  ~ScanToMapMatcher();

  /// sigma_n in use (the option, or measured on the first sweep; 0 before it).
  double point_noise_m() const;

  /// The first call defines L1 (identity) and seeds the map. `predicted`
  /// is T_L1_Lk from a trajectory if available.
  ScanMatch Add(int64_t stamp_ns, const PointsL& points, const std::optional<Pose>& predicted);

  size_t map_size() const;

  /// A map placed from outside (point-to-plane, after the first Add): the
  /// points of a sweep at T_L1_Lk join the plane map, or leave it again
  /// (the cells' sums are additive, so the map is what it was, to rounding).
  /// FreezeMap stops Add from adding keyframes of its own: it then only
  /// matches. The batch's re-matching against its trajectory uses them
  /// (BatchOptions::rematch_map).
  void AddToMap(const PointsL& points, const Pose& T_L1_Lk);
  void RemoveFromMap(const PointsL& points, const Pose& T_L1_Lk);
  void FreezeMap();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lvicalib
