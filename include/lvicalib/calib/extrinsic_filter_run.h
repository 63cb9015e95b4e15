// One pass of the error-state EKF over a recording (DESIGN.md section 5):
// IMU propagation, the board corners of every accepted image, the
// scan-matching pose of every LiDAR sweep against the first, and the board
// plane of a sweep against that of the next image, in time order. Each sweep
// is motion-compensated with the filter's own propagation and T_I_L just
// before it is matched, so the compensation improves as the filter converges.
//
// Frame W: the board frame B in the modes with the camera (the filter starts
// at the first accepted image, T_W_I = T_C_B^-1 T_I_C^-1); in the LiDAR-IMU
// mode, the gravity-aligned IMU frame of the still start (yaw and position
// are a gauge: held by a tight prior).
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "lvicalib/calib/extrinsic_chain.h"
#include "lvicalib/camera_model.h"
#include "lvicalib/ekf/extrinsic_ekf.h"
#include "lvicalib/ekf/initialization.h"
#include "lvicalib/frontend/board_plane.h"
#include "lvicalib/frontend/camera_frontend.h"
#include "lvicalib/frontend/scan_matcher.h"
#include "lvicalib/io/sensor_source.h"

namespace lvicalib {

enum class CalibrationMode { kJoint, kCameraImu, kLidarImu };
std::string CalibrationModeName(CalibrationMode m);  ///< "joint", "camera-imu", "lidar-imu"
StatusOr<CalibrationMode> ParseCalibrationMode(const std::string& name);
inline bool UsesCamera(CalibrationMode m) { return m != CalibrationMode::kLidarImu; }
inline bool UsesLidar(CalibrationMode m) { return m != CalibrationMode::kCameraImu; }

/// What the front-ends and the initialization hand to the filter.
struct CalibrationData {
  // Camera (modes with the camera).
  const CameraModel* camera = nullptr;
  std::vector<Vec3> corners_B;               ///< board corners by id
  std::vector<const CameraFrame*> frames;    ///< accepted, in time order
  std::optional<BoardExtent> board_extent;   ///< for the camera-LiDAR planes
  // IMU.
  const std::vector<ImuSample>* imu = nullptr;
  ImuNoise noise;
  StillStart still;
  const PoseTrajectory* gyro = nullptr;  ///< IntegrateGyro at still.b_g (carries gravity to the first image)
  // LiDAR (modes with the LiDAR).
  SensorSource* source = nullptr;
  std::string lidar_topic;
  TimeFieldSpec lidar_time;
  ScanFilterOptions scan_filter;
  /// The LiDAR's point-to-plane noise sigma_n, m (the rig's range_noise_m,
  /// else measured by the initialisation's odometry): the matchers' and the
  /// board-plane RANSAC's thresholds follow it (frontend/scan_matcher.h).
  double lidar_point_noise_m = 0;
  ScanMatcherOptions MatcherBase() const {
    ScanMatcherOptions o;
    o.point_noise_m = lidar_point_noise_m;
    return o;
  }
  // Initial extrinsics and their 1-sigma ([rotation rad; translation m]).
  Pose T_I_C0, T_I_L0;
  Vec6 sigma_I_C0 = Vec6::Constant(0.3), sigma_I_L0 = Vec6::Constant(0.3);
  // Initial clock offsets (t_I = t_S + dt_I_S, s) and their 1-sigma; a
  // sigma of 0 holds the offset (--fixed-time-offsets).
  double dt_I_C0 = 0, dt_I_L0 = 0;
  double sigma_dt_I_C0 = 0, sigma_dt_I_L0 = 0;
  /// Optional prior means for the batch (the camchain's timeshift_cam_imu).
  std::optional<double> prior_dt_I_C;

  /// Streams every sweep of the LiDAR topic to `on_scan`, with progress
  /// under `stage` on a terminal.
  Status ForEachSweep(const std::string& stage, bool progress, const std::function<void(LidarScan&&)>& on_scan) const;
};

struct FilterRunOptions {
  double pixel_sigma = 0.5;  ///< corner noise, px
  /// Until T_I_C's translation 1-sigma drops below settled_translation_m,
  /// corners use at least start_pixel_sigma.
  double start_pixel_sigma = 0.5, settled_translation_m = 0.01;
  /// Scan-pose noise: the matcher's covariance (inverse of its information)
  /// times `scan_covariance_scale`, plus these floors (1-sigma) for what the
  /// matcher cannot see: the map's own error and residual distortion.
  double scan_covariance_scale = 10.0;
  /// Covariance matching of the scan poses: the matcher's covariance is a
  /// Hessian's (it ignores the map's error and the correlation of a
  /// structured scene's residuals), right within a factor that depends on
  /// the LiDAR and the scene. Every scan_noise_block scan updates the
  /// scan-pose covariance's factor is set from the innovations so far
  /// (ekf/innovation_scale.h: the median NIS of a consistent filter is the
  /// chi-square median), never below 1 (the floors above stay). 30 updates
  /// (3 s at 10 Hz) between steps: the first step's median then has a
  /// relative 1-sigma near 0.25. 0 turns it off.
  int scan_noise_block = 30;
  double scan_rotation_floor_deg = 0.03;
  double scan_translation_floor_m = 0.003;
  /// Board-plane noise model (residuals/camera_lidar_plane.h):
  /// kIndependent (the default): n and d independent, isotropic in angle,
  /// the fit's own sigmas (LiDAR: distance rms / sqrt(n), tilt rms / (half
  /// the board's size sqrt(n)); camera: the board pose's covariance)
  /// floored by the four values below.
  /// kCoupled: the full covariances from the statistics (the LiDAR's
  /// FitPlaneWithRangeNoise, the camera's BoardPlaneCovarianceInCamera), with
  /// the tilt-distance correlation, plus the four values below added as a
  /// tilt about the plane's centre and a shift along its normal. Each model
  /// is right in isolation against Monte Carlo
  /// (tests/frontend/plane_covariance_test.cc), but kCoupled pulls T_I_L's
  /// yaw by 0.05-0.07 degrees on the short suite (a systematic in the plane
  /// pairs it exposes and kIndependent's floors hide, not yet found), so it
  /// is for studies (--plane-noise coupled), not the default.
  enum class PlaneNoiseModel { kIndependent, kCoupled };
  /// The odometry's drift as a filter state (ExtrinsicEkf::Options::
  /// model_odometry_drift; off, the default, is the paper's form).
  bool model_odometry_drift = false;
  PlaneNoiseModel plane_noise_model = PlaneNoiseModel::kIndependent;
  /// 1-sigma: the floors (kIndependent) or the added noise (kCoupled) for
  /// what the statistics cannot see (deskew residue, a range bias that
  /// varies over the board, a beam or lens model error).
  double lidar_plane_angle_deg = 0.5, lidar_plane_distance_m = 0.003;
  double camera_plane_angle_deg = 0.03, camera_plane_distance_m = 0.0005;
  /// A sweep's board plane is searched only with an accepted image this near.
  double plane_image_window_s = 0.1;
  double history_period_s = 0.05;  ///< history rows at most this often
  /// Measurements closer in time than this share one batch node (each
  /// reaches it by its clock shift, residuals/time_offset.h): a
  /// preintegration over a few microseconds carries almost no noise and,
  /// between states an update moved apart, makes the batch diverge. 2 ms is
  /// below one sample of a 400 Hz IMU; the first-order shift across it errs
  /// by 10 um at 5 m/s^2.
  double min_node_gap_s = 0.002;
  bool progress = true;
};

/// One row of the filter's history: the extrinsics as [roll, pitch, yaw]
/// degrees and [x, y, z] metres, with their 3-sigma in the same units.
struct FilterHistoryRow {
  double t_s = 0;  ///< since the filter's start
  Vec6 I_C, I_L, three_sigma_I_C, three_sigma_I_L;
  double dt_I_C_s = 0, dt_I_L_s = 0, three_sigma_dt_I_C_s = 0, three_sigma_dt_I_L_s = 0;
};

/// The filter's state at a measurement time: the nodes of the batch problem.
/// Its time t_ns is on the IMU clock: an image stamped t_C is placed at
/// t_C + dt_I_C and a sweep stamped t_L at t_L + dt_I_L with the offsets
/// in use then, so node.t_ns - stamp is the offset it was placed with.
struct TrajectoryNode {
  int64_t t_ns = 0;
  Pose T_W_I;
  Vec3 v_W = Vec3::Zero(), b_g = Vec3::Zero(), b_a = Vec3::Zero();
  Vec3 omega_I = Vec3::Zero();  ///< bias-corrected angular rate at t_ns, rad/s
  int frame = -1;  ///< index into CalibrationData::frames, if an image was used here
  int64_t scan_stamp_ns = -1;  ///< the LiDAR stamp of the sweep placed here, if any
};

/// A sweep's scan-matching pose against the first sweep (node indices).
/// A scan-matching pose of the sweep at `node` in the LiDAR frame of the
/// sweep at `reference_node` (the first matched sweep, or for the batch
/// with BatchOptions::scan_pose_reference the previous), with its
/// covariance (residuals/lidar_imu_pose.h).
struct ScanPoseObservation {
  int reference_node = -1;
  int node = -1;
  Pose T_Lref_Lk;
  Mat6 covariance = Mat6::Identity();
};


/// A sweep's board plane and the next image's (node indices), with 1-sigma.
struct PlanePairObservation {
  int scan_node = -1, frame_node = -1;
  PlaneObservation plane_L, plane_C;
  PlaneCovariance covariance_L = PlaneCovariance::Zero(), covariance_C = PlaneCovariance::Zero();
};

using Mat14 = Eigen::Matrix<double, 14, 14>;

struct FilterSolution {
  CalibrationMode mode = CalibrationMode::kJoint;
  Pose T_I_C, T_I_L;
  Mat12 covariance = Mat12::Zero();  ///< [dT_I_C; dT_I_L], rotation then translation
  double dt_I_C_s = 0, dt_I_L_s = 0;  ///< t_I = t_S + dt_I_S
  /// [dT_I_C; dT_I_L; d dt_I_C; d dt_I_L] (14x14, rad, m, s); its top-left 12x12 is `covariance`.
  Mat14 covariance_with_offsets = Mat14::Zero();
  Vec3 g_W = Vec3::Zero(), b_g = Vec3::Zero(), b_a = Vec3::Zero();
  int corner_updates = 0, scan_updates = 0, plane_updates = 0, rejected = 0;
  /// Updates refused because their innovation covariance was not positive definite.
  int singular_updates = 0;
  int corner_gated = 0, scan_gated = 0, plane_gated = 0;  ///< refused by the gate, per family
  /// The scan-pose covariance's final factor from covariance matching
  /// (FilterRunOptions::scan_noise_block); the batch uses it too.
  double scan_noise_scale = 1.0;
  int64_t scans = 0, scans_matched = 0, planes_found = 0;
  std::vector<std::string> warnings;  ///< weakly observed directions, skipped data
  std::vector<FilterHistoryRow> history;
  double wall_s = 0;
  // What the batch refinement starts from.
  std::vector<TrajectoryNode> nodes;
  int first_scan_node = -1;  ///< the node of the first matched sweep (frame L1)
  std::vector<ScanPoseObservation> scan_poses;
  std::vector<PlanePairObservation> plane_pairs;

  ChainedExtrinsic T_C_L() const { return ChainCameraLidar(T_I_C, T_I_L, covariance); }
  Vec6 SigmaI_C() const { return covariance.block<6, 6>(0, 0).diagonal().cwiseSqrt(); }
  Vec6 SigmaI_L() const { return covariance.block<6, 6>(6, 6).diagonal().cwiseSqrt(); }
  double SigmaDtI_C() const { return std::sqrt(std::max(0.0, covariance_with_offsets(12, 12))); }
  double SigmaDtI_L() const { return std::sqrt(std::max(0.0, covariance_with_offsets(13, 13))); }
};

/// The covariance given to a scan-matching pose: the matcher's (inverse of
/// its information) scaled, plus the floors of `options`.
Mat6 ScanCovariance(const Mat6& information, const FilterRunOptions& options);

/// Covariance of an image's board plane [n_C, d_C] under the options'
/// plane_noise_model (the board's centre from `extent`, when given).
PlaneCovariance CameraPlaneNoise(const CameraFrame& frame, const BoardExtent* extent, const FilterRunOptions& options);
/// Covariance of a sweep's board plane [n_L, d_L] under the options'
/// plane_noise_model.
PlaneCovariance LidarPlaneNoise(const LidarBoardPlane& plane, const BoardExtent& extent,
                                const FilterRunOptions& options);

/// The board plane of a deskewed sweep whose IMU pose is T_W_Ik (W = the
/// board frame, so the board is predicted at T_I_L^-1 T_W_Ik^-1), searched
/// only when the board's outline is known and an accepted image lies within
/// plane_image_window_s of the sweep (scan.stamp_ns on the IMU clock; the
/// images' stamps plus dt_I_C_ns). On success fills `out`'s plane_L and LiDAR sigmas.
bool FindSweepBoardPlane(const CalibrationData& data, const FilterRunOptions& options, const LidarScan& scan,
                         const Pose& T_W_Ik, const Pose& T_I_L, int64_t dt_I_C_ns, PlanePairObservation* out);

/// Fails, saying what is missing, when the mode's data is not there (no
/// accepted images, no LiDAR topic) or the filter diverges (NaN).
StatusOr<FilterSolution> RunExtrinsicFilter(const CalibrationData& data, CalibrationMode mode,
                                            const FilterRunOptions& options);

}  // namespace lvicalib
