// The batch refinement (DESIGN.md section 6): the EKF's states initialise a
// Ceres problem over the whole recording, with nodes at every image used and
// every sweep (the filter's TrajectoryNode list), IMU preintegration and bias
// random-walk factors between consecutive nodes, the three residual
// families (factors/), optional extrinsic priors, then the extrinsics'
// marginal covariance (the Schur complement of the data's information onto
// them; ceres::Covariance only as a check, --check-covariance). Outer iterations re-deskew and re-match the sweeps and
// re-extract the board planes with the smoothed trajectory and T_I_L, and
// re-solve, until the extrinsics move less than a tolerance.
//
// Gauge: with the camera, W is the board frame (fixed by the corners);
// LiDAR-IMU alone, the first node is held constant. Gravity lives on
// SphereManifold<3> with its magnitude from the rig YAML.
// The Ceres types stay in the .cc files (STYLE.md section 5). The batch
// takes the filter's solution as its start and the measurement models the
// filter used (MeasurementModelOptions), never the filter's own options.
//
// Files: batch_refinement.cc (the outer iterations), batch_problem.cc (the
// problem, its solve and residual statistics), batch_marginals.cc
// (covariance, weak directions), sweep_rematch.cc (smoothed trajectory,
// re-matching), batch_state.h (the state and the observations).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "lvicalib/calib/extrinsic_filter_run.h"
#include "lvicalib/config/ground_truth.h"
#include "lvicalib/pose_trajectory.h"

namespace lvicalib {

/// Which sweep the batch's scan-pose factors compare a sweep with.
enum class ScanPoseReference {
  kFirstScan,     ///< the first matched sweep, kept to the end (z = T_L1_Lk)
  kPreviousScan,  ///< the previous matched sweep: z_prev^-1 z_k (RelativeScanPoseBetween)
};

/// The map each sweep is matched against when the batch re-matches
/// (src/calib/sweep_rematch.h).
enum class RematchMap {
  /// Scan-to-map odometry, as in the filter's pass: each keyframe joins the
  /// map at its own matched pose, so the map drifts with the odometry.
  kOdometry,
  /// The keyframes placed at the smoothed trajectory's poses (T_W_Ik and
  /// T_I_L of the last solve), each sweep matched against all of them, a
  /// keyframe with its own points left out.
  kTrajectory,
  /// kTrajectory in the joint mode, kOdometry in the LiDAR-IMU mode.
  kTrajectoryInJoint,
};

struct BatchOptions {
  std::string linear_solver = "sparse_normal_cholesky";  ///< or "sparse_schur"
  std::string loss = "huber";                            ///< "huber", "cauchy" or "none"
  double loss_scale_px = 1.0;                            ///< robust-loss scale for pixels
  double loss_scale_sigma = 3.0;  ///< for scan poses and planes, in their sigmas
  int max_iterations = 50;
  /// Ceres' convergence tests (Solver::Options): the relative cost change
  /// and the relative step below which a solve stops. 1e-9 and 1e-10: well
  /// below the extrinsics' 1-sigma in relative terms (1e-5 on the default
  /// suites), so the solve's own stopping error never shows in a result.
  double function_tolerance = 1e-9, parameter_tolerance = 1e-10;
  int threads = 0;  ///< 0: all cores
  /// Diagnostic (--check-covariance): also compute ceres::Covariance
  /// (SuiteSparseQR) and report the largest difference from the Schur
  /// covariance, normalised by sigma_i sigma_j. Costs the QR.
  bool check_covariance = false;
  int max_outer_iterations = 3;
  /// Noise re-estimated from the data (variance components): after each
  /// outer iteration, each LiDAR family's variance is scaled by the mean
  /// square of its residuals whitened by the model as given (times, for the
  /// scan poses, the correlation inflation below), never below the
  /// sensors' models (planes: 1; scan poses: min_scan_noise_scale below),
  /// and the solve repeats once more
  /// with the final scales before the covariance, so ceres::Covariance
  /// reflects what the residuals show. On top of the filter's scan-pose
  /// scale (FilterSolution::scan_noise_scale).
  /// The scan poses' variance is also scaled by the correlation in time of
  /// their whitened residuals, 1 + 2 sum of the positive lag autocorrelations
  /// up to max_correlation_lag sweeps: sweeps matched against one map share
  /// its error, which per-sweep covariances treat as independent (on
  /// 16-ring LiDARs the truth ended 3 sigma out with white-looking RMS).
  /// 50 sweeps: 5 s at 10 Hz, longer than a keyframe's reach.
  bool estimate_family_noise = true;
  int max_correlation_lag = 50;  ///< 0: no correlation inflation
  /// Variance components over each family's redundancy (BatchProblem::
  /// Redundancy: its rows less what the estimate absorbs), Foerstner's
  /// estimator, instead of over its rows, which is biased low wherever the
  /// nodes absorb part of the residuals (LiDAR-IMU alone: the scan poses
  /// are most of what fixes the nodes).
  /// Off by default: it costs two sparse factorisations and a solve per
  /// residual row at every rescale (10 s on the 60 s default suite) and moved
  /// the scan poses' scale by 6-19 % on the short suite.
  bool noise_over_redundancy = false;
  /// The batch's scan-pose model: the measurement model's covariance (the
  /// matcher's, MeasurementModelOptions) times scan_covariance_scale plus
  /// these floors (1-sigma), times the filter's innovation factor
  /// (FilterSolution::scan_noise_scale), times the variance scale estimated
  /// above, which never goes below min_scan_noise_scale. The defaults are
  /// the filter's (FilterRunOptions::scan_covariance_scale): conservative.
  /// Measured with tools/consistency.sh against the bare model (1, no
  /// floors, noise_over_redundancy on): on 28 noise draws of the 12 s short
  /// suite the bare model gave a smoothed joint mean NEES of 13.7 of 14
  /// (consistent; this model: 6.6) and LiDAR-IMU 9.7 of 7 (this: 1.1), but
  /// on the 60 s default suite a NEES of 45-59 of 14 for one draw (T_I_L's
  /// sigma 4x smaller than this model's): over a longer recording more
  /// sweeps share the map's drift, which the residuals' correlation
  /// (inflation 2.6-2.8) does not show. So the bare model is for studies.
  double scan_covariance_scale = 10.0;
  double scan_rotation_floor_deg = 0.03, scan_translation_floor_m = 0.003;
  double min_scan_noise_scale = 1.0;
  /// The scan-pose factors' reference sweep. The first (default): each
  /// factor ties a sweep to the first one, the long baselines carrying the
  /// rotation's information, and the odometry's drift is taken up by the
  /// correlation inflation above. The previous sweep (as the filter does):
  /// the drift cancels, but 50-100 ms baselines carry far less of R_I_L.
  /// Measured on 8 random rigs (30 s): against the previous sweep the
  /// smoothed T_I_L rotation erred 0.03-0.34 degree where against the first
  /// it erred 0.003-0.03 on the same rigs, one of them 5.7 sigma out, so
  /// the first stays the default.
  ScanPoseReference scan_pose_reference = ScanPoseReference::kFirstScan;
  /// The re-matching's map. The odometry's map drifts: its error is common
  /// to every later sweep and does not average out over noise draws (the
  /// scan poses' errors at the truth are mostly drift: their increments'
  /// white part came out negative on vlp16). Placed by the smoothed
  /// trajectory, the map holds no odometry drift, and a sweep's own points
  /// are left out so that a match does not agree with its prediction by
  /// construction; the first outer iteration still solves with the filter's
  /// odometry poses, and each later one re-places the map. Measured with
  /// tools/consistency.sh on vlp16 (4 draws each; README, "Consistency"):
  /// the joint smoothed T_I_L roll erred -0.016 +- 0.005 degree against
  /// -0.066 +- 0.011 with the odometry map at 2 cm range noise, -0.007 +-
  /// 0.002 against -0.025 +- 0.007 at 0.5 cm, and dt_I_L -11 +- 5 us against
  /// +85 +- 27 us; on the 60 s default suite the errors stayed within
  /// 0.0003 degree / 0.02 mm and the run took 6 % longer; since the map is
  /// placed in a pass of its own over the sweeps (sweep_rematch.h), the
  /// peak RSS is no higher than the odometry map's. In the LiDAR-IMU mode
  /// the trajectory is the LiDAR's own, so the map carries the lever arm's
  /// error back into the matches: on vlp16 at 2 cm its smoothed NEES rose
  /// from 17 to 33 of 7 with its errors about unchanged, hence the default.
  RematchMap rematch_map = RematchMap::kTrajectoryInJoint;
  /// The map's drift as a state (residuals/lidar_imu_pose.h, "The drift as
  /// a state"): each matched sweep k gets a drift d_k (6), a random walk
  /// from the first sweep, the map's origin; the scan-pose factor
  /// (factors/lidar_imu_pose_drift_factor.h) whitens r_k - d_k by the
  /// sweep's own noise, its matcher covariance C_k times a white scale,
  /// and each step of the walk (factors/scan_drift_walk_factor.h) has C_k
  /// times a drift scale times the sweeps' spacing in sweep periods. The
  /// four scales (white and drift, rotation and translation) are fitted to
  /// the scan-pose residuals before every solve (SplitScanNoise: the
  /// increments' variance 2w + q and lag-1 autocovariance -w), nothing
  /// fixed. It replaces, for the scan poses, scan_covariance_scale, its
  /// floors, the filter's innovation factor, the variance component and
  /// the correlation inflation above: the sweeps' common error is then in
  /// the model instead of spread over every sweep. Needs scan_pose_reference
  /// kFirstScan; where the fit fails (fewer than 4 sweeps, increments not
  /// anticorrelated: at the filter's state the state's own error dominates
  /// them, so the first pass usually keeps the model above) the batch warns
  /// and keeps the model above.
  /// Off by default: measured with tools/consistency.sh on 30 draws of the
  /// short suite it is overconfident, a smoothed mean NEES of 21.9 of 14
  /// joint and 10.1 of 7 LiDAR-IMU (bands 12.2-16.0 and 5.7-8.4; the
  /// default model: 6.6 and 1.1, conservative), the T_I_L roll and pitch at
  /// 1.6-2.2 sigma RMS, and their RMSE 1.5-3.7x the default model's, though
  /// its T_I_L translation RMSE is 0.55-0.71x in LiDAR-IMU and its joint
  /// T_I_C rotation 0.73-0.80x. On 8 of those draws it looked consistent
  /// (15.6 and 7.0): 8 draws do not decide. Tried and dropped: the four
  /// scales by variance components over their redundancy (the drift scale
  /// fell in every round, 0.27 to 0.039 of the matcher's variance in 8,
  /// where the truth shows 0.11; NEES 28.3) and the walk on translation
  /// alone (28.5). The data do not support a random walk in the residual's
  /// tangent at the level the increments show: the map's error has another
  /// shape. On 12 draws of paper_suite (60 s) the joint smoothed NEES was
  /// 35.1 of 14, the white rotation fitted at 0.007-0.08 of the matcher's.
  /// For studies of that.
  bool scan_pose_drift = false;
  /// A noise scale that moved by less than this fraction does not earn
  /// another solve (0.1: the scale's own relative error from a few hundred
  /// residuals is of that order).
  double noise_scale_tolerance = 0.1;
  /// How far the batch may move a clock offset from the filter's, s: the
  /// nodes stay at the filter's times and the measurements reach them by a
  /// first-order shift (residuals/time_offset.h), whose error at 5 ms is
  /// 0.5 a dt^2 = 62 um at 5 m/s^2; the filter's offsets are within 0.1 ms.
  double max_offset_change_s = 0.005;
  double outer_tolerance_deg = 0.002, outer_tolerance_m = 2e-4;
  /// Re-integrate a preintegration when its node's bias moved further.
  double reintegrate_gyro_bias = 2e-3, reintegrate_accel_bias = 2e-2;
  /// Priors from the rig YAML (optional), [rotation rad; translation m].
  std::optional<Pose> prior_T_I_C, prior_T_I_L;
  Vec6 prior_sigma_I_C = Vec6::Ones(), prior_sigma_I_L = Vec6::Ones();
  /// A direction of the extrinsics whose 1-sigma from the data alone
  /// (priors left out) exceeds these is reported as weakly observed.
  double weak_rotation_deg = 0.2, weak_translation_m = 0.01;
  bool progress = true;
};

struct BatchIteration {
  int ceres_iterations = 0;
  double rematch_s = 0;  ///< re-deskewing and re-matching the sweeps before the solve (0 in the first)
  double solve_s = 0;
  double initial_cost = 0, final_cost = 0;
  /// How far the extrinsics moved in this outer iteration.
  double change_I_C_deg = 0, change_I_C_m = 0, change_I_L_deg = 0, change_I_L_m = 0;
  double change_dt_I_C_s = 0, change_dt_I_L_s = 0;
  int scans_matched = 0, plane_pairs = 0;  ///< observations the solve used
};

/// A bias the observations of a family share. Over its n observations of
/// whitened residuals r_i (no robust loss), weighted by w_i, the robust
/// loss's rho' (an outlier the solve down-weighted counts as little here):
/// the weighted mean m, the weighted scatter S about it (measured: the
/// noise model's scale is the RMS check's business; a conservative model
/// would otherwise hide a bias), n_eff = (sum w)^2 / sum w^2 and
///   T^2 = n_eff m^T S^-1 m,
/// chi-square with `dof` (the rows with spread) for independent zero-mean
/// errors (less after the fit, which absorbs part of every mean), reported
/// as z, its one-sided normal deviate (Wilson-Hilferty). A bias b (in
/// units of the spread) that the observations share and the estimate
/// cannot absorb gives T^2 ~ n b^2. All rows together: a board's stand in
/// the LiDAR plane fit tilts the plane along a direction that two whitened
/// rows share (means of 0.21 and 0.20 sigmas, 4.2 standard errors each,
/// over 363 planes of random rig 2 in 20 s: z = 4.9, chi-square 36.7 of 4;
/// with the stand left out 1.9), and the plane noise model since
/// 2026-12-22 is conservative in some rows (spread 0.3-0.9 sigmas).
struct ResidualBias {
  int observations = 0;
  int rows = 0;
  int dof = 0;        ///< rows with spread
  double chi2 = 0;    ///< T^2
  double z = 0;       ///< T^2's normal deviate (above)
  int row = -1;       ///< 0-based, in the family's residual order (residuals/*.h): the largest |row_z|
  double mean = 0;    ///< that row's weighted mean, in sigmas: sum w r / sum w
  double row_z = 0;   ///< that row's mean in standard errors of it, m_j sqrt(n_eff / S_jj)
};

/// The camera-LiDAR planes' distance residual against the board's distance
/// from the camera. r_p = n_C^T p_T + d_C - d_L (residuals/
/// camera_lidar_plane.h) carries the camera-LiDAR lever arm, which is the
/// same in every pair; a board whose true size differs from the target
/// file's by a factor 1 + k puts the camera's board distance d_C (from the
/// corners) k d_C off, and the LiDAR's d_L not at all, so r_p grows by about
/// k per metre of d_C, which no constant absorbs. A LiDAR range scale error
/// does the same with the other sign. The slope is the weighted
/// least-squares fit of r_p on d_C (weights: the solve's robust-loss
/// weights), its standard error from the residuals about the line
/// (heteroscedasticity-consistent, White's), times the square root of their
/// correlation inflation in time order (CorrelationInflationOf, up to
/// BatchOptions::max_correlation_lag planes). z = slope / standard error is
/// about N(0, 1) when the sizes are right.
struct PlaneDistanceSlope {
  int planes = 0;
  double slope = 0;           ///< dr_p / dd_C, m per m (0.01: 10 mm per m, a 1 % scale)
  double standard_error = 0;  ///< of slope, m per m
  double z = 0;               ///< slope / standard_error
  double inflation = 1;       ///< the correlation inflation applied to the variance
  double d_min_m = 0, d_max_m = 0;  ///< the range of d_C
};

/// The fit of PlaneDistanceSlope to pairs (d_C, r_p) with weights w, in time
/// order. Fewer than 10 pairs, or d_C without spread, leave planes = 0.
PlaneDistanceSlope FitPlaneDistanceSlope(const std::vector<double>& d_C_m, const std::vector<double>& r_p_m,
                                         const std::vector<double>& weight, int max_lag);

struct ResidualRms {
  double pixels = 0;                              ///< corner reprojection, px
  double pose_rotation_deg = 0, pose_translation_m = 0;  ///< LiDAR-IMU
  double plane_angle_deg = 0, plane_distance_m = 0;      ///< camera-LiDAR
  /// Per family, the RMS of the residuals in units of the noise the
  /// problem assumed (whitened, no robust loss): about 1 when the noise
  /// model fits the data, below 1 when it is conservative. 0 if unused.
  double whitened_corner = 0, whitened_pose = 0, whitened_plane = 0;
  /// Per family, the shared bias of its whitened residuals.
  ResidualBias bias_corner, bias_pose, bias_plane;
  /// The planes' distance residual against the board's distance (joint only).
  PlaneDistanceSlope plane_distance_slope;
};

/// One direction of the extrinsics' information from the data alone (the
/// eigenvectors of the marginal information S of [dT_I_C; dT_I_L], each
/// axis in units of BatchOptions::weak_rotation_deg or weak_translation_m):
/// a direction is weak when its 1-sigma there exceeds 1 threshold.
struct ObservabilityDirection {
  std::string dominant;           ///< the DoF with the largest share, e.g. "T_I_L yaw of L"
  double sigma_thresholds = 0;    ///< 1 / sqrt(eigenvalue); infinite when unbounded
  double share = 0;               ///< that DoF's share of the direction (squared component)
};

/// The final solve's residuals one observation at a time (the report's
/// residual plots). `whitened`: the norm of the residual in units of the
/// noise the problem assumed, without the robust loss; `weight`: the robust
/// loss's rho'(whitened^2), 1 for an observation it left alone, towards 0
/// for one it down-weighted.
struct ObservationResiduals {
  struct Corner {
    int frame = -1;        ///< index into CalibrationData::frames
    int corner = -1;       ///< corner id
    double t_s = 0;        ///< image time on the IMU clock, s from the first node
    Eigen::Vector2d z_px = Eigen::Vector2d::Zero(), e_px = Eigen::Vector2d::Zero();  ///< detected, predicted - detected
    double weight = 1;
  };
  struct ScanPose {
    double t_s = 0;  ///< the sweep's node
    double rotation_deg = 0, translation_m = 0, whitened = 0, weight = 1;
  };
  struct Plane {
    double t_s = 0;  ///< the sweep's node
    double angle_deg = 0, distance_m = 0, whitened = 0, weight = 1;
  };
  std::vector<Corner> corners;
  std::vector<ScanPose> scan_poses;
  std::vector<Plane> planes;
  double pixel_sigma_px = 0;  ///< the corner noise the problem assumed
};

/// The information bound at the truth (calib/information_bound.cc): the
/// batch problem of the final solve, its observations unchanged, evaluated
/// with every state at the simulation's truth (the nodes from
/// gt_trajectory.csv, the extrinsics, clock offsets and gravity from gt.yaml)
/// and without robust losses. Each family's noise is the one its residuals
/// show at the truth, where a residual is the measurement's error alone: the
/// model's shape scaled by the mean square of the whitened residuals there;
/// for the scan poses (their model bare: scale 1, no floors) the per-sweep
/// white part of their errors alone, the drift of the map left out (see
/// scan_rotation below). The covariance is the inverse of that information's Schur
/// complement onto the extrinsics and clock offsets, with the priors the
/// batch used: the Cramer-Rao bound of an unbiased estimator given these
/// observations and their measured noise levels. It is not the bound of
/// the raw images and points: the corners and the scan poses are the
/// front end's outputs, their noise measured, not known.
struct InformationBound {
  bool ok = false;
  std::string failure;                ///< why ok is false
  Mat14 covariance = Mat14::Zero();   ///< order of BatchSolution::covariance_with_offsets
  /// The variance scales measured at the truth (mean square whitened
  /// residual per row; 1: the family's model as the batch states it is
  /// right). The scan poses' errors are split into per-sweep white noise
  /// (scan_rotation, scan_translation: the scales the bound uses) and a
  /// drift (the variance of its step from one sweep to the next), each
  /// whitened by its marginal in the matcher's covariance; the bound leaves
  /// the drift out, so it is a lower bound, loose where the drift dominates.
  double corners = 0, planes = 0, imu = 0, bias_walk = 0;
  double scan_rotation = 0, scan_translation = 0;
  double scan_rotation_drift = 0, scan_translation_drift = 0;
  /// The corners' share of a frame's common error: the mean over frames of
  /// n |mean whitened error|^2 / 2 over the mean square (1: independent
  /// corners; n: a frame's corners err together). Reported, not modelled.
  double corner_frame_correlation = 1;
  int nodes_outside_truth = 0;        ///< nodes the trajectory does not cover (then not ok)
};

struct BatchSolution {
  CalibrationMode mode = CalibrationMode::kJoint;
  Pose T_I_C, T_I_L;
  Mat12 covariance = Mat12::Zero();  ///< [dT_I_C; dT_I_L]: the Schur covariance (BatchProblem::Covariance)
  double dt_I_C_s = 0, dt_I_L_s = 0;  ///< t_I = t_S + dt_I_S
  /// [dT_I_C; dT_I_L; d dt_I_C; d dt_I_L] (14x14; `covariance` is its top-left 12x12).
  Mat14 covariance_with_offsets = Mat14::Zero();
  bool covariance_ok = false;
  /// BatchOptions::check_covariance: the largest difference from
  /// ceres::Covariance in units of sigma_i sigma_j; negative when not run.
  double covariance_check = -1;
  std::vector<std::string> weak_directions;  ///< from the data's marginal information
  std::vector<ObservabilityDirection> directions;  ///< every direction of it, weakest first
  ObservationResiduals residuals;                  ///< of the final solve
  /// The smoothed trajectory T_W_I at IMU rate (each node's state
  /// integrated to the next), for the report's overlays; empty if it could
  /// not be integrated.
  PoseTrajectory trajectory;
  Vec3 g_W = Vec3::Zero();
  std::vector<TrajectoryNode> nodes;  ///< the smoothed trajectory
  ResidualRms rms;
  /// The noise scales (variances) the final solve used on the scan poses
  /// (on top of the filter's scan_noise_scale) and the planes
  /// (BatchOptions::estimate_family_noise; 1: as modelled).
  double scan_pose_noise_scale = 1.0, plane_noise_scale = 1.0;
  /// The drift model's scales of the final solve (BatchOptions::
  /// scan_pose_drift), variances in units of the matcher's covariance:
  /// each sweep's own noise and the drift's growth per sweep period.
  struct ScanDrift {
    bool used = false;
    double white_rotation = 1, white_translation = 1, drift_rotation = 0, drift_translation = 0;
  } scan_drift;
  std::vector<BatchIteration> iterations;
  std::string linear_solver;
  int residual_blocks = 0, parameters = 0;
  double covariance_s = 0, wall_s = 0;
  /// With a truth that has its trajectory (RefineBatch's `truth`).
  std::optional<InformationBound> bound;

  ChainedExtrinsic T_C_L() const { return ChainCameraLidar(T_I_C, T_I_L, covariance); }
  double SigmaDtI_C() const { return std::sqrt(std::max(0.0, covariance_with_offsets(12, 12))); }
  double SigmaDtI_L() const { return std::sqrt(std::max(0.0, covariance_with_offsets(13, 13))); }
};

/// Fails (with the reason) when the problem cannot be built or solved; a
/// rank-deficient covariance is not a failure: covariance_ok is false and
/// weak_directions names the unobservable directions.
/// `truth`: a simulation's, with its trajectory: the solution gets `bound`.
StatusOr<BatchSolution> RefineBatch(const CalibrationData& data, CalibrationMode mode, const FilterSolution& filter,
                                    const MeasurementModelOptions& measurement, const BatchOptions& options,
                                    const GroundTruth* truth = nullptr);

}  // namespace lvicalib
