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
#include <string>
#include <vector>

#include "lvicalib/calib/calibration_data.h"
#include "lvicalib/calib/extrinsic_chain.h"
#include "lvicalib/calib/measurement_models.h"
#include "lvicalib/ekf/extrinsic_ekf.h"

namespace lvicalib {

struct FilterRunOptions {
  /// The measurement models, shared with the batch.
  MeasurementModelOptions measurement;
  /// Until T_I_C's translation 1-sigma drops below settled_translation_m
  /// (m), corners use at least start_pixel_sigma (px): a sub-pixel sigma on
  /// a state 10 cm off linearises badly and the gate then refuses the rest.
  double start_pixel_sigma = 0.5, settled_translation_m = 0.01;
  /// Innovation gate: an update whose NIS exceeds the chi-square quantile of
  /// this probability (at the measurement's dimension) is refused. 0.999
  /// refuses one consistent measurement in a thousand.
  double gate_probability = 0.999;
  /// Covariance matching of the scan poses: the matcher's covariance is a
  /// Hessian's (it ignores the map's error and the correlation of a
  /// structured scene's residuals), right within a factor that depends on
  /// the LiDAR and the scene. Every scan_noise_block scan updates the
  /// scan-pose covariance's factor is set from the innovations so far
  /// (ekf/innovation_scale.h: the median NIS of a consistent filter is the
  /// chi-square median), never below 1 (the floors stay). 30 updates
  /// (3 s at 10 Hz) between steps: the first step's median then has a
  /// relative 1-sigma near 0.25. 0 turns it off.
  int scan_noise_block = 30;
  /// The filter's own scan-pose noise: the measurement model's
  /// (MeasurementModelOptions: the matcher's covariance) times
  /// scan_covariance_scale, plus these floors (1-sigma), then times the
  /// innovations' factor above. The filter treats each sweep's pose as
  /// independent, but sweeps matched against one map share its error (a
  /// random walk of the keyframes), which the innovations, one sweep at a
  /// time, do not show. On 30 noise draws of the short suite
  /// (tools/consistency.sh) the innovations settled at 1.0-1.4 on the bare
  /// model and the filter's mean NEES was 28 of 14 (LiDAR-IMU alone: 18 of
  /// 7, 9 of 30 draws suspect); with these values, which the filter has
  /// used since issue 5, 6.4 of 14 (1.1 of 7). So the filter is
  /// conservative on purpose. The scan poses it hands to the batch carry the
  /// measurement model's covariance; the batch applies its own model
  /// (BatchOptions::scan_covariance_scale).
  double scan_covariance_scale = 10.0;
  double scan_rotation_floor_deg = 0.03, scan_translation_floor_m = 0.003;
  /// The odometry's drift as a filter state (ExtrinsicEkf::Options::
  /// model_odometry_drift; off, the default, is the paper's form).
  bool model_odometry_drift = false;
  /// The sweep each scan pose is measured from (ExtrinsicEkf::Options::
  /// scan_reference): the first sweep until the gate refuses one, then the
  /// odometry's last keyframe.
  ExtrinsicEkf::ScanReference scan_reference = ExtrinsicEkf::ScanReference::kLastKeyframeOnceGated;
  /// The initial state's 1-sigma where the data give no better (P0; the
  /// extrinsics' and offsets' come with CalibrationData). With the camera,
  /// the first IMU pose is the first board pose through the initial T_I_C:
  /// its error is that of T_I_C's initial rotation (a hand-eye solve, good
  /// to a degree or two) and translation (unknown to a lever arm, tens of
  /// cm). The velocity is known to be near zero when the first image falls
  /// inside the still start.
  double initial_attitude_deg = 2.0;     ///< camera modes
  double initial_position_m = 0.3;       ///< camera modes
  double initial_velocity_still_mps = 0.01, initial_velocity_moving_mps = 1.0;
  /// The gravity direction's 1-sigma (the still start's estimate carried
  /// by the gyro), deg.
  double initial_gravity_deg = 2.0;
  /// The biases' 1-sigma about the still start's: the gyro bias is
  /// measured there (rad/s), the accelerometer bias is not (m/s^2: a
  /// consumer MEMS part's turn-on bias is 0.05-0.2 m/s^2).
  double initial_gyro_bias_radps = 1e-3, initial_accel_bias_mps2 = 0.2;
  /// In the LiDAR-IMU mode, the tight prior that holds the gauge (yaw and
  /// position of the start, which nothing observes): rad and m.
  double gauge_sigma = 1e-4;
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
  /// Sweeps whose board plane was not searched: its predicted place's
  /// 3-sigma was above the search margin (early in the run).
  int64_t planes_not_searched = 0;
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

/// Fails, saying what is missing, when the mode's data is not there (no
/// accepted images, no LiDAR topic) or the filter diverges (NaN).
StatusOr<FilterSolution> RunExtrinsicFilter(const CalibrationData& data, CalibrationMode mode,
                                            const FilterRunOptions& options);

}  // namespace lvicalib
